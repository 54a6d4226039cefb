"""The study's report: ``study.json``, ``study.md`` (tables, targets, answers) and
``pareto.png`` / ``scaling.png`` (with matplotlib)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .design import ALL_BACKENDS, GPU_BACKENDS, MODES
from .targets import repeatability


def _fmt(v, nd=2) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if v != 0 and (abs(v) < 10 ** (-nd) or abs(v) >= 1e5):
            return f"{v:.2e}"
        return f"{v:.{nd}f}"
    return str(v)


def _table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return out


def _point_rows(recs: list[dict], extra: Callable | None = None) -> list[list]:
    rows = []
    for r in recs:
        lv = r["level"] if r["object"] == "sphere" else "x".join(map(str, r["level"]))
        head = [r["backend"], lv, f"{r['triangles']:,}", r["mode"]]
        head += extra(r) if extra else []
        if "error" in r:
            rows.append(head + ["error: " + r["error"][:80]] + [""] * 6)
            continue
        sh, cv = r["shading"], r["coverage"]
        rows.append(
            head
            + [
                r["time"]["median_ms"],
                sh.get("delta_e_mean"),
                sh.get("rmse"),
                sh.get("p99"),
                sh.get("max"),
                cv["area_error_px"],
                cv["mean_abs"],
            ]
        )
    return rows


_POINT_HEADER = [
    "ms",
    "dE00 mean",
    "RMSE lv",
    "p99 lv",
    "max lv",
    "cov err px",
    "cov mean",
]


def _sorted(recs):
    return sorted(
        recs,
        key=lambda r: (
            ALL_BACKENDS.index(r["backend"]),
            MODES.index(r["mode"]),
            r["triangles"],
            r["size"],
            r["spp"],
            r["interpolation"],
            r["model"],
        ),
    )


def _mb(v) -> str:
    return "-" if v is None else f"{v / 2**20:.0f}"


def _load_text(m: dict) -> str:
    a, z = m.get("load_average"), m.get("load_average_end")
    if not a:
        return ""
    end = f", {z[0]:.2f} at the end" if z else ""
    return (
        f"; load average {a[0]:.2f} at the start{end} (other processes on the "
        "machine share its cores)"
    )


def markdown(results: dict) -> str:
    """The study's Markdown report."""
    m = results["machine"]
    cfg = results["config"]
    L = [f"# Accuracy vs time ({results['study']} run)", ""]
    adapter = m.get("adapter") or {}
    L += [
        f"Machine: {m['cpu']}, {m['cores']} cores, "
        f"{_mb(m['memory_bytes'])} MiB; {m['platform']}; Python {m['python']}; "
        f"adapter {adapter.get('device', 'none')} ({adapter.get('adapter_type', '-')}, "
        f"{adapter.get('backend_type', '-')}, {adapter.get('description', '-')}); "
        f"wgpu {m['versions'].get('wgpu')}, numpy {m['versions'].get('numpy')}, "
        f"pygfx {m['versions'].get('pygfx') or 'absent'}, "
        f"pyvista {m['versions'].get('pyvista') or 'absent'}. "
        f"Started {results['started']}, {results['wall_seconds']:.0f} s wall"
        + _load_text(m)
        + ".",
        "",
    ]
    for b, why in m.get("backends_absent", {}).items():
        L.append(f"- backend `{b}` not measured: {why}.")
    L += [
        "",
        f"Frame time: median of {cfg['frames']} frames after {cfg['warmup']} warm-up "
        "frames, 8-bit image read back. Errors against the analytic surface: shading "
        "on interior pixels in linear 8-bit levels (lv) and CIEDE2000; coverage over "
        "the silhouette band (`cov err px`: summed |coverage - true area coverage|, "
        f"truth {cfg['truth_samples']}x{cfg['truth_samples']} rays a pixel).",
        "",
        "## Targets",
        "",
    ]
    rows = []
    for t in results["targets"]:
        met = {True: "met", False: "**missed**", None: "not measured"}[t["met"]]
        want = ("<= " if t.get("lower_is_better") else ">= ") + f"{t['want']:g}x"
        per = ", ".join(f"{k}: {v:.2f}" for k, v in t["per_scene"].items())
        rows.append([t["target"], want, t["ratio"], met, per, t.get("note", "")])
    L += _table(["target", "want", "measured", "", "per scene", "note"], rows)
    L += ["", "## Answers", ""]
    L += [f"- {a}" for a in results["answers"]] or ["- (no tessellation data)"]
    L += ["", "![Pareto plot](pareto.png)", ""]
    slices_text = {
        "tessellation": "Sphere, icosphere subdivisions, every shading mode and "
        f"backend, {cfg['size']}x{cfg['size']}.",
        "torus": f"Torus (major x minor sections), {cfg['torus_size']}x"
        f"{cfg['torus_size']}.",
        "interpolation": "Perspective-correct vs screen-space interpolation.",
        "model": "Phong (R.V)^n vs Blinn-Phong (N.H)^n, the same n = 40 (the truth "
        "uses the same model).",
        "resolution": "Output size (Phong).",
        "supersampling": "Samples per pixel (s x s sub-samples, box filter), Phong, "
        f"{cfg['spp_size']}x{cfg['spp_size']}.",
    }
    extras = {
        "interpolation": ("interp", lambda r: [r["interpolation"]]),
        "model": ("model", lambda r: [r["model"]]),
        "resolution": ("size", lambda r: [r["size"]]),
        "supersampling": ("spp", lambda r: [r["spp"]]),
    }
    for name, text in slices_text.items():
        recs = [r for r in results["points"] if name in r.get("slices", ())]
        if not recs:
            continue
        L += [f"## {name}", "", text, ""]
        col, fn = extras.get(name, (None, None))
        header = ["backend", "level", "triangles", "mode"] + ([col] if col else [])
        L += _table(header + _POINT_HEADER, _point_rows(_sorted(recs), fn))
        L.append("")
    L += ["## precision (f32 vs f64 lighting kernel)", ""]
    if results["precision"]:
        L += [
            "Per-pixel Phong lighting of the standard sphere in "
            "`benchmarks/wgsl/precision.wgsl`, the scene moved `offset` units from the "
            "origin; errors against float64 numpy in linear 8-bit levels; `flips`: "
            "pixels whose 8-bit level differs from float64's.",
            "",
        ]
        L += _table(
            [
                "offset",
                "variant",
                "max lv",
                "RMSE lv",
                "p99 lv",
                "flips %",
                "GPU ms",
                "wall ms",
            ],
            [
                [
                    f"{r['offset']:g}",
                    r["variant"],
                    r["max_levels"],
                    r["rmse_levels"],
                    r["p99_levels"],
                    100 * r["level_flip_fraction"],
                    r["gpu_ms"],
                    r["wall_ms"],
                ]
                for r in results["precision"]
            ],
        )
        L += [""] + [f"- {s}" for s in results["precision_summary"]]
    else:
        L.append("Not measured: no wgpu adapter.")
    L += ["", "## peers and floor", ""]
    fl = results.get("floor")
    if fl:
        L.append(
            f"Floor (clear + readback of an empty rgba32float {fl['size']}x{fl['size']}"
            f" frame): {fl['median_ms']:.2f} ms (clear pass on the GPU "
            f"{_fmt(fl['clear_pass_gpu_ms'], 3)} ms)."
        )
        L.append("")
    for sc in results["peers"]["scenes"]:
        L.append(
            f"Sphere, {sc['triangles']:,} triangles, {sc['size']}x{sc['size']}, Phong:"
        )
        L.append("")
        rows = []
        for b, brec in sc["backends"].items():
            rows.append([b, brec.get("median_ms"), "", brec.get("error", "")])
        for p, prec in sc["peers"].items():
            if prec.get("ok"):
                rows.append([f"{p} {prec.get('version')}", prec["median_ms"], "", ""])
            else:
                rows.append([p, None, "", prec.get("reason", "")])
        for k, v in sc["ratios"].items():
            rows.append([f"ratio {k}", None, v, ""])
        L += _table(["renderer", "ms", "ratio", "note"], rows)
        L.append("")
    rep = repeatability(results)
    if any(len(v) > 1 for v in rep.values()):
        L += [
            "Repeatability: the standard scene (81,920 triangles, 512x512, Phong) "
            "timed in several slices of this run (median ms each):",
            "",
        ]
        for b, v in rep.items():
            ms = [t for _, t in v]
            L.append(
                f"- {b}: "
                + ", ".join(f"{t:.1f} ({w})" for w, t in v)
                + (f"; max/min {max(ms) / min(ms):.2f}" if len(ms) > 1 else "")
            )
        L.append("")
    sc = results["scaling"]
    L += ["## scaling", ""]
    rows = []
    for r in sc["triangles"] + sc["resolution"]:
        t = r.get("time", {})
        peak, before = r.get("peak_rss_bytes"), r.get("rss_before_bytes")
        rows.append(
            [
                r["backend"],
                f"{r['triangles']:,}",
                r["size"],
                t.get("median_ms"),
                _mb(peak),
                _mb(peak - before) if peak is not None and before else "-",
                _mb(r.get("gpu_bytes")),
                r.get("error", ""),
            ]
        )
    for f in sc["floor"]:
        rows.append(["floor", "0", f["size"], f["median_ms"], "-", "-", "-", ""])
    L += _table(
        ["backend", "triangles", "size", "ms", "peak RSS MiB", "+ first frames MiB",
         "GPU MiB", "note"],
        rows,
    )  # fmt: skip
    L.append("")
    for b, e in sc.get("exponents", {}).items():
        parts = []
        if "triangles_all" in e:
            a, z = e["triangles_range"]
            parts.append(
                f"time ~ triangles^{e['triangles_all']:.2f} overall, "
                f"^{e['triangles_last_two']:.2f} from {a:,} to {z:,}"
            )
        if "resolution_all" in e:
            parts.append(f"time ~ pixels^{e['resolution_all']:.2f}")
        L.append(f"- {b}: " + "; ".join(parts))
    hows = {r.get("gpu_bytes_how") for r in sc["triangles"] if r.get("gpu_bytes_how")}
    for h in sorted(hows):
        L.append(f"- GPU bytes: {h}.")
    L.append(
        "- Peak RSS: the process's largest resident set sampled over the point's "
        "first two frames (where buffers are allocated), everything resident "
        "included; `+ first frames`: its growth over those frames (a lower bound: "
        "memory freed by earlier points is reused before the RSS grows). On a "
        "software adapter GPU memory is host memory and is included."
    )
    L.append("")
    return "\n".join(L)


def _pareto(xs, ys) -> list[int]:
    order = np.argsort(xs)
    best = math.inf
    keep = []
    for i in order:
        if ys[i] < best:
            keep.append(int(i))
            best = ys[i]
    return keep


def plot(results: dict, out_dir: Path) -> list[Path]:
    """``pareto.png`` (shading and silhouette error against frame time) and
    ``scaling.png``; returns the paths written (none without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    written = []
    pts = [r for r in results["points"] if "time" in r]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5.2))
    styles = {"reference": ":", "pipeline": "-", "compute": "--"}
    colours = {"flat": "tab:blue", "gouraud": "tab:orange", "phong": "tab:green"}
    tess = [
        r
        for r in pts
        if "tessellation" in r["slices"] and r["shading"].get("delta_e_mean")
    ]
    allx, ally = [], []
    for b in ALL_BACKENDS:
        for mode in MODES:
            rs = sorted(
                (r for r in tess if r["backend"] == b and r["mode"] == mode),
                key=lambda r: r["triangles"],
            )
            if not rs:
                continue
            x = [r["time"]["median_ms"] for r in rs]
            y = [r["shading"]["delta_e_mean"] for r in rs]
            allx += x
            ally += y
            ax1.plot(x, y, styles[b], marker="o", ms=3, color=colours[mode],
                     label=f"{mode}, {b}")  # fmt: skip
            for r, xi, yi in zip(rs, x, y, strict=True):
                if b != "reference":
                    ax1.annotate(str(r["level"]), (xi, yi), fontsize=6,
                                 xytext=(2, 2), textcoords="offset points")  # fmt: skip
    if allx:
        keep = _pareto(allx, ally)
        ax1.plot([allx[i] for i in keep], [ally[i] for i in keep], color="k",
                 ds="steps-post", lw=0.8, alpha=0.5, label="Pareto front")  # fmt: skip
    ax1.set(xscale="log", yscale="log", xlabel="frame time (ms)",
            ylabel="mean CIEDE2000 vs analytic (interior pixels)",
            title=f"shading error vs time (sphere, {results['config']['size']} px;"
            " labels: subdivisions)")  # fmt: skip
    ax1.legend(fontsize=7, ncol=2)
    ax1.grid(True, which="both", alpha=0.3)
    ss = [r for r in pts if "supersampling" in r["slices"]]
    levels = sorted({r["level"] for r in ss})
    level_colour = {lv: f"C{i}" for i, lv in enumerate(levels)}
    for b in GPU_BACKENDS:
        for lv in sorted({r["level"] for r in ss if r["backend"] == b}):
            rs = sorted(
                (r for r in ss if r["backend"] == b and r["level"] == lv),
                key=lambda r: r["spp"],
            )
            x = [r["time"]["median_ms"] for r in rs]
            y = [max(r["coverage"]["area_error_px"], 1e-3) for r in rs]
            ax2.plot(x, y, styles[b], marker="s", ms=3, color=level_colour[lv],
                     label=f"{b}, subdivisions {lv}")  # fmt: skip
            for r, xi, yi in zip(rs, x, y, strict=True):
                ax2.annotate(f"{r['spp']}", (xi, yi), fontsize=6, xytext=(2, 2),
                             textcoords="offset points")  # fmt: skip
    ax2.set(xscale="log", yscale="log", xlabel="frame time (ms)",
            ylabel="silhouette error: sum |coverage - true coverage| (px)",
            title="coverage error vs time (labels: samples per pixel)")  # fmt: skip
    if ss:
        ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = out_dir / "pareto.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    sc = results["scaling"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for b in GPU_BACKENDS:
        rs = [r for r in sc["triangles"] if r["backend"] == b and "time" in r]
        if rs:
            ax1.plot([r["triangles"] for r in rs],
                     [r["time"]["median_ms"] for r in rs], styles[b], marker="o",
                     label=b)  # fmt: skip
        rs = [r for r in sc["resolution"] if r["backend"] == b and "time" in r]
        if rs:
            ax2.plot([r["size"] ** 2 for r in rs],
                     [r["time"]["median_ms"] for r in rs], styles[b], marker="o",
                     label=b)  # fmt: skip
    if sc["floor"]:
        ax2.plot([f["size"] ** 2 for f in sc["floor"]],
                 [f["median_ms"] for f in sc["floor"]], "k:", marker="x",
                 label="floor (clear + readback)")  # fmt: skip
    ax1.set(xscale="log", yscale="log", xlabel="triangles", ylabel="frame time (ms)",
            title="512x512, Phong")  # fmt: skip
    ax2.set(xscale="log", yscale="log", xlabel="pixels", ylabel="frame time (ms)",
            title="81,920 triangles, Phong")  # fmt: skip
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = out_dir / "scaling.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_outputs(results: dict, out_dir: Path, plots: bool = True) -> dict[str, Path]:
    """Write study.json, study.md and (with matplotlib) the plots into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"json": out_dir / "study.json", "markdown": out_dir / "study.md"}
    paths["json"].write_text(
        json.dumps(results, indent=1, default=_json_default) + "\n", encoding="utf-8"
    )
    paths["markdown"].write_text(markdown(results), encoding="utf-8")
    if plots:
        for p in plot(results, out_dir):
            paths[p.stem] = p
    return paths
