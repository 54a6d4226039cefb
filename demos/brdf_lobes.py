"""The Phong, Blinn-Phong and Cook-Torrance specular lobes as polar plots (lecture
6.3).

The specular term as a function of the viewing direction V in the plane of
incidence, for light arriving 30 and 60 degrees from the normal N (rows) and the
Phong ``max(R.V, 0)^n`` and Blinn-Phong ``max(N.H, 0)^n`` terms (columns), computed
by :func:`gpu_shading.lighting.phong_specular` and
:func:`gpu_shading.lighting.blinn_specular`. You should see lobes around the mirror
direction R that narrow as the shininess n grows. In this plane the Blinn-Phong lobe
is wider for the same n, since the angle between N and H is half the angle between R
and V (Blinn with 4n is close to Phong with n). At 60 degrees the wide lobes run into
the horizon (V at 90 degrees) before they fall to zero.

The third column is the physically based Cook-Torrance term of
:func:`gpu_shading.lighting.cook_torrance` (GGX, height-correlated Smith; F0 = 1, a
perfect metal, so that Schlick's Fresnel factor is 1 and the lobe is D and Vis alone;
no diffuse), ``pi D Vis (N.L)`` scaled to a peak of 1 per curve, at the roughness that
matches each n (Walter et al. 2007, eq. 32 via Beckmann: ``alpha = sqrt(2 / (n + 2))``,
roughness = sqrt(alpha)). Its lobes are about as wide as Blinn-Phong's for the same
n, but they are not symmetric about R: at 60 degrees they lean past the mirror
direction towards grazing views (the off-specular peak the microfacet model predicts
for real surfaces), and the roughest ones flatten where masking and shadowing eat
the light.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gpu_shading.lighting import blinn_specular, cook_torrance, phong_specular

INCIDENCE_DEG = (30.0, 60.0)
SHININESS = (1.0, 5.0, 20.0, 100.0)


def direction(theta_deg) -> np.ndarray:
    """Unit vectors in the xz-plane at ``theta_deg`` from the normal (0, 0, 1),
    positive towards +x: float64 [..., 3]."""
    t = np.radians(np.asarray(theta_deg, np.float64))
    return np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], axis=-1)


def lobes(incidence_deg: float, n: float, samples: int = 721):
    """Viewing angles (degrees, -90..90) and the Phong and Blinn-Phong specular terms
    for light from ``-incidence_deg``: three float64 [samples] arrays."""
    theta_v = np.linspace(-90.0, 90.0, samples)
    V = direction(theta_v)
    N = np.broadcast_to(direction(0.0), V.shape)
    L = np.broadcast_to(direction(-incidence_deg), V.shape)
    return theta_v, phong_specular(N, L, V, n), blinn_specular(N, L, V, n)


def matched_roughness(n: float) -> float:
    """The Cook-Torrance roughness whose GGX lobe is about as wide as a Phong lobe of
    shininess ``n``: ``alpha = sqrt(2 / (n + 2))`` (Walter et al. 2007, eq. 32, the
    Beckmann-Phong match), roughness = sqrt(alpha)."""
    return float(np.sqrt(np.sqrt(2.0 / (n + 2.0))))


def cook_torrance_lobe(incidence_deg: float, n: float, samples: int = 721):
    """Viewing angles (degrees) and the Cook-Torrance specular term ``pi D Vis F
    (N.L)`` (F0 = 1, so F = 1; no diffuse) at :func:`matched_roughness` ``(n)``,
    scaled to a maximum of 1: two float64 [samples] arrays."""
    theta_v = np.linspace(-90.0, 90.0, samples)
    V = direction(theta_v)
    N = np.broadcast_to(direction(0.0), V.shape)
    L = np.broadcast_to(direction(-incidence_deg), V.shape)
    zero = np.zeros(V.shape)
    ct = cook_torrance(N, L, V, zero, zero + 1.0, matched_roughness(n), 0.0)[:, 0]
    return theta_v, ct / ct.max()


def render(out_dir="out") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(SHININESS)))
    models = (
        ("Phong", "max(R.V, 0)^n"),
        ("Blinn-Phong", "max(N.H, 0)^n"),
        ("Cook-Torrance", "pi D Vis (N.L), peak 1"),
    )
    # Polar axes keep a square box even when they show a half disc, which sits in
    # the middle half of it; so the boxes are placed by hand, overlapping, and the
    # titles are figure text above each half disc.
    n_rows, n_cols = len(INCIDENCE_DEG), len(models)
    cell_w, cell_h, top, bottom = 5.0, 3.0, 0.5, 0.35  # inches
    fig = plt.figure(figsize=(cell_w * n_cols, cell_h * n_rows + top + bottom))
    W, H = fig.get_size_inches()
    axes = np.empty((n_rows, n_cols), dtype=object)
    disc_w = cell_w - 0.9
    for i in range(n_rows):
        for j in range(n_cols):
            x0 = j * cell_w + 0.45
            y0 = bottom + (n_rows - 1 - i) * cell_h + 0.3  # the half disc's base
            axes[i, j] = fig.add_axes(
                (x0 / W, (y0 - disc_w / 4) / H, disc_w / W, disc_w / H),
                projection="polar",
            )
    for row, inc in zip(axes, INCIDENCE_DEG, strict=True):
        for ax, (name, formula) in zip(row, models, strict=True):
            ax.set_theta_zero_location("N")
            ax.set_theta_direction(-1)  # positive angles to the right of N
            ax.set_thetamin(-90)
            ax.set_thetamax(90)
            ax.set_thetagrids(range(-90, 91, 30))
            ax.set_rlim(0.0, 1.0)
            ax.set_rticks([0.25, 0.5, 0.75, 1.0])
            ax.tick_params(labelsize=8)
            for n, c in zip(SHININESS, colours, strict=True):
                theta_v, phong, blinn = lobes(inc, n)
                spec = phong if name == "Phong" else blinn
                if name == "Cook-Torrance":
                    theta_v, spec = cook_torrance_lobe(inc, n)
                ax.plot(np.radians(theta_v), spec, color=c, lw=1.6)
            t_l, t_r = np.radians(-inc), np.radians(inc)
            ax.annotate(
                "",
                xy=(t_l, 0.0),
                xytext=(t_l, 1.0),
                arrowprops={"arrowstyle": "-|>", "color": "#e67e22", "lw": 1.6},
            )
            ax.plot([0, 0], [0, 1], color="0.35", lw=0.9)
            ax.plot([t_r, t_r], [0, 1], color="#c0392b", lw=0.9, ls="--")
            box = ax.get_position()
            fig.text(
                0.5 * (box.x0 + box.x1),
                box.y0 + 0.75 * box.height + 0.4 / H,
                f"{name}  {formula},  light {inc:g}° from N",
                ha="center",
                fontsize=9,
            )
    handles = [
        Line2D(
            [], [], color=c, lw=1.6, label=f"n = {n:g} (r {matched_roughness(n):.2f})"
        )
        for n, c in zip(SHININESS, colours, strict=True)
    ] + [
        Line2D([], [], color="#e67e22", lw=1.6, label="L (incoming light)"),
        Line2D([], [], color="0.35", lw=0.9, label="N"),
        Line2D([], [], color="#c0392b", lw=0.9, ls="--", label="R (mirror of L)"),
    ]
    fig.legend(
        handles=handles, loc="outside lower center", ncol=7, fontsize=8, frameon=False
    )
    fig.suptitle(
        "Specular lobes in the plane of incidence (radius: specular term, angle: "
        "viewing direction V from N)",
        fontsize=11,
    )
    path = out / "brdf_lobes.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(render())
