"""The study's targets and answers, computed from its measurements.

Each target of the issue becomes a measured ratio (the worst case over the measured
scenes) with ``want``, ``met`` (None: not measured) and a ``note`` that says where the
time goes when it is missed; :func:`answers` gives plain sentences from the
tessellation slice.
"""

from __future__ import annotations

from gpu_shading.shading import ShadingMode

from .design import ALL_BACKENDS, MODES
from .precision import precision_summary
from .scenes import STANDARD_SIZE, STANDARD_SUBDIVISIONS


def summarise(results: dict) -> dict:
    """(Re)compute the targets, answers and precision sentences of ``results`` from
    its measurements (in place; returned)."""
    results["targets"] = targets(results)
    results["answers"] = answers(results)
    results["precision_summary"] = precision_summary(results["precision"])
    return results


def _median(rec) -> float | None:
    t = rec.get("time") if isinstance(rec, dict) else None
    if t is None and isinstance(rec, dict):
        t = rec if "median_ms" in rec else None
    return None if t is None else t.get("median_ms")


def _where_time_goes(rec: dict) -> str:
    t = rec.get("time", rec)
    parts = []
    if t.get("stages_ms"):
        parts.append(
            "stages "
            + ", ".join(
                f"{k} {v:.1f} ms" for k, v in t["stages_ms"].items() if v >= 0.05
            )
        )
    if t.get("gpu_passes_ms"):
        top = sorted(t["gpu_passes_ms"].items(), key=lambda kv: -kv[1])[:4]
        parts.append("GPU passes " + ", ".join(f"{k} {v:.1f} ms" for k, v in top))
    return "; ".join(parts) or "no stage timings"


def targets(results: dict) -> list[dict]:
    """The issue's targets as measured ratios: ``ratio`` (the worst case over the
    measured scenes), ``want``, ``met`` (None: not measured) and a ``note``."""
    out = []
    tri = [r for r in results["scaling"]["triangles"] if "time" in r]
    failed = [r for r in results["scaling"]["triangles"] if "error" in r]
    absent = results["machine"].get("backends_absent", {})

    def with_failures(note: str, lo: int, hi: int = 1 << 62) -> str:
        f = [
            f"{r['backend']} failed at {r['triangles']:,} triangles: {r['error']}"
            for r in failed
            if lo <= r["triangles"] <= hi
        ]
        return "; ".join([note] * bool(note) + f)

    def t_of(backend, n):
        for r in tri:
            if r["backend"] == backend and r["triangles"] == n:
                return r
        return None

    # 1. compute >= 3x faster than pipeline on >= 300k triangles at 512^2.
    big = sorted({r["triangles"] for r in tri if r["triangles"] >= 300_000})
    ratios = {}
    for n in big:
        c, p = t_of("compute", n), t_of("pipeline", n)
        if c and p:
            ratios[n] = _median(p) / _median(c)
    t1 = {
        "id": "compute_vs_pipeline",
        "target": "compute >= 3x faster than pipeline, >= 300k triangles, 512x512",
        "want": 3.0,
        "per_scene": {str(k): v for k, v in ratios.items()},
    }
    if ratios:
        worst = min(ratios, key=ratios.get)
        t1.update(ratio=ratios[worst], met=ratios[worst] >= 3.0)
        if not t1["met"]:
            t1["note"] = (
                f"missed by {3.0 / ratios[worst]:.2f}x at {worst:,} triangles; "
                f"compute: {_where_time_goes(t_of('compute', worst))}; "
                f"pipeline: {_where_time_goes(t_of('pipeline', worst))}"
            )
    else:
        t1.update(ratio=None, met=None)
        t1["note"] = "not measured: " + (
            absent.get("compute") or "no compute/pipeline frame on >= 300k triangles"
        )
    t1["note"] = with_failures(t1.get("note", ""), 300_000)
    out.append(t1)

    # 2. every backend >= 8x faster than pygfx; 3. compute >= 4x faster than PyVista.
    scenes = results["peers"]["scenes"]
    for peer, backends, want, tid in (
        ("pygfx", None, 8.0, "vs_pygfx"),
        ("pyvista", ("compute",), 4.0, "compute_vs_pyvista"),
    ):
        per = {}
        reasons = []
        for sc in scenes:
            prec = sc["peers"].get(peer)
            if not prec or not prec.get("ok"):
                reasons.append(prec.get("reason") if prec else f"{peer} not run")
                continue
            for b, brec in sc["backends"].items():
                if backends is not None and b not in backends:
                    continue
                if "median_ms" in brec:
                    key = f"{b}@{sc['triangles']}"
                    per[key] = prec["median_ms"] / brec["median_ms"]
        who = "every backend" if backends is None else " and ".join(backends)
        rec = {
            "id": tid,
            "target": f"{who} >= {want:g}x faster than {peer}, same scene",
            "want": want,
            "per_scene": per,
        }
        if per:
            worst = min(per, key=per.get)
            rec.update(ratio=per[worst], met=all(v >= want for v in per.values()))
            misses = {k: v for k, v in per.items() if v < want}
            parts = []
            for b in dict.fromkeys(k.split("@")[0] for k in misses):
                k = min((k for k in misses if k.startswith(b + "@")), key=per.get)
                n = k.split("@")[1]
                sc = next(x for x in scenes if str(x["triangles"]) == n)
                part = (
                    f"{b} at {int(n):,} triangles: {per[k]:.2f}x "
                    f"({sc['backends'][b]['median_ms']:.1f} vs {peer} "
                    f"{sc['peers'][peer]['median_ms']:.1f} ms; "
                    f"{want / per[k]:.1f}x short"
                )
                if b == "reference":
                    part += ", the float64 numpy oracle)"
                else:
                    part += f"; {_where_time_goes(sc['backends'][b])})"
                parts.append(part)
            if parts:
                rec["note"] = "missed: " + "; ".join(parts)
        else:
            rec.update(ratio=None, met=None)
            why = reasons[0] if reasons else None
            if backends is not None and "compute" in absent:
                why = absent["compute"]
            rec["note"] = f"not measured: {why or 'no scene'}"
        out.append(rec)

    # 4. the standard scene within 10x of the floor.
    std = next((s for s in scenes if s["subdivisions"] == STANDARD_SUBDIVISIONS), None)
    # The floor measured beside the standard scene, else the run's own.
    floor = (std or {}).get("floor") or results.get("floor")
    per = {}
    if floor and std:
        for b, brec in std["backends"].items():
            if "median_ms" in brec:
                per[b] = brec["median_ms"] / floor["median_ms"]
    rec = {
        "id": "standard_vs_floor",
        "target": "standard scene (81,920 triangles, 512x512, Phong) within 10x of "
        "the empty frame (clear + readback)",
        "want": 10.0,
        "per_scene": per,
        "lower_is_better": True,
    }
    gpu_per = {b: v for b, v in per.items() if b != "reference"}
    if gpu_per:
        worst = max(gpu_per, key=gpu_per.get)
        rec.update(ratio=gpu_per[worst], met=all(v <= 10.0 for v in gpu_per.values()))
        parts = []
        for b, v in gpu_per.items():
            if v <= 10.0:
                continue
            part = (
                f"{b}: {v:.1f}x ({std['backends'][b]['median_ms']:.1f} vs "
                f"{floor['median_ms']:.2f} ms, {v / 10.0:.1f}x over; "
                f"{_where_time_goes(std['backends'][b])}"
            )
            few = [r for r in tri if r["backend"] == b]
            if few:
                r0 = min(few, key=lambda r: r["triangles"])
                part += (
                    f"; the same pixels with {r0['triangles']:,} triangles: "
                    f"{_median(r0):.1f} ms"
                )
            parts.append(part + ")")
        if "reference" in per:
            parts.append(f"reference (the oracle): {per['reference']:.0f}x")
        if parts:
            rec["note"] = "; ".join(parts)
    else:
        rec.update(ratio=None, met=None, note="not measured: no GPU backend ran")
    out.append(rec)

    # 5. cost within 1.1x of linear from 1.3M to 5.2M triangles.
    per = {}
    for b in {r["backend"] for r in tri}:
        a, z = t_of(b, 1_310_720), t_of(b, 5_242_880)
        if a and z:
            per[b] = (_median(z) / _median(a)) / (5_242_880 / 1_310_720)
    rec = {
        "id": "linear_1m3_5m2",
        "target": "frame time within 1.1x of linear from 1.3M to 5.2M triangles "
        "(t(5.2M) / t(1.3M) / 4)",
        "want": 1.1,
        "per_scene": per,
        "lower_is_better": True,
    }
    if per:
        worst = max(per, key=per.get)
        rec.update(ratio=per[worst], met=all(v <= 1.1 for v in per.values()))
        if not rec["met"]:
            rec["note"] = (
                f"{worst}: {per[worst]:.2f}x of linear; at 5.2M: "
                f"{_where_time_goes(t_of(worst, 5_242_880))}"
            )
    else:
        rec.update(
            ratio=None,
            met=None,
            note="not measured: needs the 1.3M and 5.2M triangle frames (full run)",
        )
    rec["note"] = with_failures(rec.get("note", ""), 1_310_720, 5_242_880)
    out.append(rec)
    return out


def repeatability(results: dict) -> dict[str, list[tuple[str, float]]]:
    """Every frame time of the standard scene (sphere, 81,920 triangles, 512 x 512,
    Phong) measured in this run, per backend: (where, median ms). Their spread shows
    how much the machine's load moved the numbers during the run."""
    out: dict[str, list] = {}
    for r in results["points"]:
        if (
            r["object"] == "sphere"
            and r["level"] == STANDARD_SUBDIVISIONS
            and ShadingMode(r["mode"]).per_pixel
            and r["size"] == STANDARD_SIZE
            and r["spp"] == 1
            and r["interpolation"] == "perspective"
            and r["model"] == "phong"
            and "time" in r
        ):
            where = "+".join(r["slices"])
            out.setdefault(r["backend"], []).append((where, r["time"]["median_ms"]))
    for sc in results["peers"]["scenes"]:
        if sc["subdivisions"] == STANDARD_SUBDIVISIONS:
            for b, t in sc["backends"].items():
                if "median_ms" in t:
                    out.setdefault(b, []).append(("peers", t["median_ms"]))
    sc = results["scaling"]
    for key in ("triangles", "resolution"):
        for r in sc.get(key, []):
            if (
                r["subdivisions"] == STANDARD_SUBDIVISIONS
                and r["size"] == STANDARD_SIZE
                and "time" in r
            ):
                where = f"scaling ({key})"
                out.setdefault(r["backend"], []).append((where, r["time"]["median_ms"]))
    return out


def answers(results: dict) -> list[str]:
    """Plain answers computed from the tessellation slice, e.g. Phong on 1,280
    triangles against Gouraud on 20,480."""
    pts = [
        r
        for r in results["points"]
        if "tessellation" in r.get("slices", ()) and "time" in r and "shading" in r
    ]

    def get(backend, mode, level):
        for r in pts:
            if r["backend"] == backend and r["mode"] == mode and r["level"] == level:
                return r
        return None

    lines = []
    backends = sorted({r["backend"] for r in pts}, key=ALL_BACKENDS.index)
    for b in backends:
        for lp, lg in ((3, 5), (3, 6), (4, 6)):
            p, g = get(b, "phong", lp), get(b, "gouraud", lg)
            if not (p and g) or "delta_e_mean" not in p["shading"]:
                continue
            ps, gs = p["shading"], g["shading"]
            ep, eg = ps["delta_e_mean"], gs["delta_e_mean"]
            tp, tg = p["time"]["median_ms"], g["time"]["median_ms"]
            verdict = "more" if ep < eg else "less"
            lines.append(
                f"{b}: Phong on {p['triangles']:,} triangles is {verdict} accurate "
                f"than Gouraud on {g['triangles']:,} on average (mean dE00 {ep:.3f} "
                f"vs {eg:.3f}; p99 dE00 {ps['delta_e_p99']:.2f} vs "
                f"{gs['delta_e_p99']:.2f}; max {ps['max']:.1f} vs {gs['max']:.1f} "
                f"levels; silhouette error {p['coverage']['area_error_px']:.0f} vs "
                f"{g['coverage']['area_error_px']:.0f} px) at "
                f"{100 * tp / tg:.0f} % of its time ({tp:.1f} vs {tg:.1f} ms)."
            )
        for thr in (1.0, 0.5):
            best = {}
            for mode in MODES:
                ok = [
                    r
                    for r in pts
                    if r["backend"] == b
                    and r["mode"] == mode
                    and r["shading"].get("delta_e_mean", 1e9) < thr
                ]
                if ok:
                    best[mode] = min(ok, key=lambda r: r["time"]["median_ms"])
            if best:
                lines.append(
                    f"{b}: cheapest frame with mean dE00 < {thr:g}: "
                    + "; ".join(
                        f"{m} {r['triangles']:,} triangles, "
                        f"{r['time']['median_ms']:.1f} ms "
                        f"(dE00 {r['shading']['delta_e_mean']:.3f})"
                        for m, r in best.items()
                    )
                    + "".join(
                        f"; {m}: none below {thr:g}" for m in MODES if m not in best
                    )
                    + "."
                )
    return lines
