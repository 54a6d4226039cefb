"""Mach bands on flat, Gouraud and Phong shading, measured (lecture 6.4).

A 12-sided cylinder lit from the front left, diffuse only, rendered three times. For
each shading mode you should see the rendered strip, the luminance along its middle
scanline (black) with the response of a difference-of-Gaussians model of the eye's
lateral inhibition (orange), and that model's band signal: what it sees brighter
(> 0) or darker (< 0) than the luminance is. Flat shading has a step at every edge
and a bright/dark pair of bands beside it, far off the band plot's scale; Gouraud is
continuous but bends at every edge, which gives a bright line there; Phong bends much
less and its lines are fainter still. The table of the measured jumps is printed
and written next to the figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gpu_shading import perception

#: The band plots share this vertical range, so the modes compare at a glance.
BAND_YLIM = 0.012


def render(out_dir="out", backend: str = "reference") -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    setup = perception.mach_band_scene()
    results = perception.measure_all(backend, setup)
    text = perception.table(results)
    print(text)

    fig = plt.figure(figsize=(10, 11.5), layout="constrained")
    rows = fig.subfigures(len(results), 1, hspace=0.02)
    for sub, (mode, m) in zip(rows, results.items(), strict=True):
        ax_img, ax_y, ax_d = sub.subplots(
            3, 1, sharex=True, height_ratios=[0.9, 2.0, 1.3]
        )
        W, H = m.strip.shape[1], m.strip.shape[0]
        ax_img.imshow(m.strip, extent=(0, W, H, 0), aspect="auto")
        ax_img.axhline(H // 2 + 0.5, color="#39f", lw=0.8, alpha=0.7)
        ax_img.set_yticks([])
        ax_img.set_title(
            f"{mode}:  max |C0| = {m.max_c0:.3f},  max |C1| = {m.max_c1:.3f} per "
            f"radius,  largest band = {m.max_band:.4f}",
            fontsize=10,
            loc="left",
        )
        ax_y.plot(m.x_px, m.luminance, color="k", lw=1.2, label="luminance Y")
        ax_y.plot(m.x_px, m.response, color="#e67e22", lw=1.0, label="DoG response")
        ax_y.set_ylim(-0.05, 1.0)
        ax_y.set_ylabel("Y (linear)")
        ax_d.axhline(0.0, color="0.6", lw=0.6)
        ax_d.plot(m.x_px, np.clip(m.band, -BAND_YLIM, BAND_YLIM), color="#c0392b")
        ax_d.set_ylim(-BAND_YLIM * 1.08, BAND_YLIM * 1.08)
        ax_d.set_ylabel("band D")
        for ax in (ax_y, ax_d):
            for xe in m.edges_px:
                ax.axvline(xe, color="#39f", ls=":", lw=0.9)
            ax.grid(alpha=0.25)
        if m.max_band > BAND_YLIM:
            # Centred between the middle two edges, where flat's D is zero.
            ax_d.text(
                0.5 * (m.edges_px[1] + m.edges_px[2]),
                BAND_YLIM * 0.95,
                f"clipped at ±{BAND_YLIM}:\n{mode} reaches ±{m.max_band:.3f}",
                fontsize=8,
                va="top",
                ha="center",
            )
        if mode == "flat":
            ax_y.legend(loc="lower center", fontsize=8, ncol=2, frameon=False)
    rows[-1].axes[-1].set_xlabel(
        "window x (px); dotted: polygon edges that are measured"
    )
    model = next(iter(results.values())).model
    fig.suptitle(
        "Mach bands: luminance profile across a 12-sided cylinder and a lateral-"
        f"inhibition eye (DoG, sigma {model.sigma_center_px} / "
        f"{model.sigma_surround_px} px, surround weight {model.surround_weight})",
        fontsize=10,
    )
    path = out / "mach_bands.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    table_path = out / "mach_bands.txt"
    table_path.write_text(text + "\n", encoding="utf-8")
    return [path, table_path]


if __name__ == "__main__":
    for p in render():
        print(p)
