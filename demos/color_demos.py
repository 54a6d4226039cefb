"""Colour-model demos of lecture 6.1, computed with gpu_shading.color (numpy, 2D only).

``render(out_dir)`` writes four PNGs and prints the Weber-Fechner step sizes:

* ``cie1931_xy.png`` -- the CIE 1931 xy chromaticity diagram. You should see the
  horseshoe-shaped spectral locus (from the analytic CMF fit of Wyman, Sloan & Shirley
  2013) labelled in nm, drawn over 420-645 nm where the fit's chromaticity is close to
  the CIE data, closed at the bottom by the straight purple line; inside it the
  sRGB gamut triangle filled with its colours at full brightness (white near the
  middle, saturated red, green and blue at the corners), the rest of the horseshoe --
  real colours that an sRGB display cannot show -- in light grey, and the white points
  E (1/3, 1/3) and D65 (0.3127, 0.3290) marked close together near the centre.
* ``lab_slice_L60.png`` -- the a*b* plane at L* = 60. You should see a lopsided
  island of displayable colours (orange-yellow at the top, green at the upper left,
  blue at the bottom, magenta at the lower right, neutral at the centre), bounded by
  the faces of the RGB cube, in a grey sea of (a*, b*) pairs that have no sRGB colour
  at this lightness.
* ``gamma_ramp.png`` -- 16 steps of equal linear intensity written to the display
  without correction (top: dark, with most of the steps crowded into the bright end)
  and through the sRGB gamma LUT (bottom: steps of visibly similar size except in the
  darks), plus the same as smooth ramps.
* ``weber_fechner.png`` -- Fechner's law (the lecture calls it "Lechner's law"):
  nine grey patches equidistant in intensity (top: the dark steps look large, the
  bright ones small) against nine equidistant in perceived lightness L* (bottom: even
  steps). The step sizes are printed to stdout.

Run ``python -m demos.color_demos [OUT_DIR]`` (default ``out/color``).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from gpu_shading import color

#: Wavelengths of the spectral locus drawn (nm). Outside 420-645 nm the fitted CMFs
#: are so small that their ratios, the chromaticity, drift off the CIE locus (at 380
#: and 700 nm by more than 0.1); inside, the fit is within 0.016 of the CIE 1931
#: chromaticities (tests/unit/test_color.py). 645 nm is where the fit's x is largest.
LOCUS_NM = np.arange(420.0, 646.0, 1.0)
LABELLED_NM = (460, 470, 480, 490, 500, 510, 520, 540, 560, 580, 600, 620)


def _pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (imported on use so that
    importing this module has no side effects)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def spectral_locus(wavelength_nm: np.ndarray = LOCUS_NM) -> np.ndarray:
    """xy chromaticities of monochromatic light: float64 [len(wavelength_nm), 2]."""
    XYZ = color.cie1931_cmf(wavelength_nm)
    return color.xyz_to_xyy(XYZ)[:, :2]


def chromaticity_image(size: int = 600) -> tuple[np.ndarray, tuple[float, ...]]:
    """RGBA image float [size, size, 4] of the xy plane over x in [0, 0.8], y in
    [0, 0.9] (row 0 at the top): sRGB-displayable chromaticities in colour at full
    brightness, other chromaticities inside the spectral locus light grey, the rest
    transparent. Returns the image and its matplotlib extent."""
    from matplotlib.path import Path as MplPath

    extent = (0.0, 0.8, 0.0, 0.9)
    x = np.linspace(extent[0], extent[1], size)
    y = np.linspace(extent[3], extent[2], size)
    xy = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    # Y = 1 at every chromaticity; only the direction of RGB matters below.
    xyY = np.column_stack([xy, np.ones(len(xy))])
    rgb = color.xyz_to_rgb(color.xyy_to_xyz(xyY))
    displayable = np.all(rgb >= 0.0, axis=1) & (xy[:, 1] > 0)
    inside = MplPath(spectral_locus()).contains_points(xy)  # closed by the purple line
    brightest = rgb / np.max(np.where(displayable[:, None], rgb, 1.0), axis=1)[:, None]
    image = np.zeros((len(xy), 4))
    image[inside, :3] = 0.85
    image[inside, 3] = 1.0
    image[displayable, :3] = color.linear_to_srgb(brightest[displayable])
    image[displayable, 3] = 1.0
    return image.reshape(size, size, 4), extent


def chromaticity_diagram(out_dir: Path) -> Path:
    """The CIE 1931 xy diagram with the sRGB gamut (``cie1931_xy.png``)."""
    plt = _pyplot()
    image, extent = chromaticity_image()
    locus = spectral_locus()
    primaries = color.SRGB_PRIMARIES_XY
    fig, ax = plt.subplots(figsize=(6.4, 7.0), dpi=100)
    ax.imshow(image, extent=extent, interpolation="bilinear")
    ax.plot(*locus.T, color="k", lw=1.2, label="spectral locus")
    ax.plot(*locus[[0, -1]].T, color="purple", lw=1.5, label="purple line")
    ax.plot(
        *np.vstack([primaries, primaries[:1]]).T,
        color="k",
        lw=0.8,
        ls="--",
        label="sRGB gamut",
    )
    for nm in LABELLED_NM:
        px, py = spectral_locus(np.array([float(nm)]))[0]
        ax.plot(px, py, "k.", ms=3)
        ax.annotate(
            f"{nm}",
            (px, py),
            textcoords="offset points",
            fontsize=7,
            xytext=(6 if px > 0.2 else -18, 2),
        )
    ax.plot(*color.E_XY, "o", mfc="none", mec="k", label="E")
    ax.plot(*color.D65_XY, "k+", ms=9, label="D65")
    ax.set(
        xlabel="x",
        ylabel="y",
        xlim=extent[:2],
        ylim=extent[2:],
        title="CIE 1931 chromaticity diagram",
    )
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    path = out_dir / "cie1931_xy.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def lab_slice_image(L: float = 60.0, size: int = 512) -> np.ndarray:
    """sRGB-encoded float [size, size, 3] of the a*b* plane at lightness L, a* to the
    right and b* up over [-128, 128]; (a*, b*) outside the sRGB gamut are mid grey."""
    a = np.linspace(-128.0, 128.0, size)
    b = np.linspace(128.0, -128.0, size)
    A, B = np.meshgrid(a, b)
    lab = np.stack([np.full_like(A, L), A, B], axis=-1)
    rgb = color.xyz_to_rgb(color.lab_to_xyz(lab))
    in_gamut = np.all((rgb >= 0.0) & (rgb <= 1.0), axis=-1)
    return np.where(in_gamut[..., None], color.linear_to_srgb(rgb), 0.5)


def lab_slice(out_dir: Path, L: float = 60.0) -> Path:
    """The a*b* plane at fixed L* (``lab_slice_L60.png``)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 5.6), dpi=100)
    ax.imshow(lab_slice_image(L), extent=(-128, 128, -128, 128))
    ax.axhline(0, color="k", lw=0.4)
    ax.axvline(0, color="k", lw=0.4)
    ax.set(xlabel="a*", ylabel="b*", title=f"CIE L*a*b* at L* = {L:g} (grey: not sRGB)")
    path = out_dir / f"lab_slice_L{L:g}.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def gamma_ramp(out_dir: Path, steps: int = 16) -> Path:
    """Equal linear steps without and with gamma correction (``gamma_ramp.png``)."""
    plt = _pyplot()
    lut = color.gamma_lut("srgb")
    stepped = np.repeat(np.linspace(0.0, 1.0, steps), 512 // steps)
    smooth = np.linspace(0.0, 1.0, 512)
    rows = []
    for linear in (stepped, smooth):
        rgb = np.repeat(linear[:, None], 3, axis=1)
        rows.append(color.quantize(rgb))  # written as is: the display's gamma darkens
        rows.append(color.apply_lut(rgb, lut))  # through the lecture's 3 x 256 LUT
    labels = [
        "steps, uncorrected",
        "steps, sRGB LUT",
        "ramp, uncorrected",
        "ramp, sRGB LUT",
    ]
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 4.0), dpi=100)
    for ax, row, label in zip(axes, rows, labels, strict=True):
        ax.imshow(np.repeat(row[None], 40, axis=0), interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(label, fontsize=9, loc="left")
    fig.suptitle("Equal steps of linear intensity on an sRGB display", y=1.02)
    path = out_dir / "gamma_ramp.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    reached = len(np.unique(lut[0]))
    print(
        f"sRGB gamma LUT: the 256 linear codes reach {reached} of 256 output codes; "
        f"outputs 1..{int(lut[0, 1]) - 1} are never produced (linear 8 bits lose the "
        "darks)"
    )
    return path


def weber_fechner_ramps(steps: int = 9) -> dict[str, np.ndarray]:
    """Relative luminance Y (white = 1) and lightness L* of two ramps of ``steps``
    greys: equidistant in Y, and equidistant in L*."""
    Y_equal = np.linspace(0.0, 1.0, steps)
    L_equal = np.linspace(0.0, 100.0, steps)
    grey_lab = np.stack([L_equal, np.zeros(steps), np.zeros(steps)], axis=-1)
    return {
        "Y of equal-intensity steps": Y_equal,
        "L* of equal-intensity steps": color.xyz_to_lab(
            Y_equal[:, None] * color.D65_WHITE_XYZ
        )[:, 0],
        "Y of equal-lightness steps": color.lab_to_xyz(grey_lab)[:, 1],
        "L* of equal-lightness steps": L_equal,
    }


def weber_fechner(out_dir: Path, steps: int = 9) -> Path:
    """Fechner's law: equal intensity steps vs equal lightness steps
    (``weber_fechner.png``); prints both ramps' step sizes."""
    plt = _pyplot()
    ramps = weber_fechner_ramps(steps)

    def show(values: np.ndarray) -> str:
        return np.array2string(values, precision=3, suppress_small=True)

    up = ramps["Y of equal-intensity steps"], ramps["L* of equal-intensity steps"]
    even = ramps["L* of equal-lightness steps"], ramps["Y of equal-lightness steps"]
    print(
        "Fechner's law (lecture: 'Lechner's law'): perceived lightness grows like the"
    )
    print("log of intensity over most of the range; CIE L* (a cube root) models it.")
    print(f"{steps} steps equidistant in intensity:")
    print(f"  Y   {show(up[0])}")
    print(f"  dY  {show(np.diff(up[0]))}")
    print(f"  dL* {show(np.diff(up[1]))}")
    print(f"{steps} steps equidistant in perceived lightness L*:")
    print(f"  L*  {show(even[0])}")
    print(f"  dL* {show(np.diff(even[0]))}")
    print(f"  dY  {show(np.diff(even[1]))}")
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 2.8), dpi=100)
    for ax, key, title in (
        (axes[0], "Y of equal-intensity steps", "equidistant in intensity Y"),
        (axes[1], "Y of equal-lightness steps", "equidistant in lightness L*"),
    ):
        # A grey of relative luminance Y is shown as sRGB-encoded Y.
        patch = color.linear_to_srgb(ramps[key])
        ax.imshow(
            np.repeat(patch[None, :], 3, axis=0)[..., None].repeat(3, axis=-1),
            interpolation="nearest",
            aspect="auto",
        )
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(title, fontsize=9, loc="left")
    fig.suptitle(f"Fechner's law: {steps} greys", y=1.04)
    path = out_dir / "weber_fechner.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def render(out_dir: str | os.PathLike = "out/color") -> list[Path]:
    """Write all colour demos into ``out_dir`` (created if needed); return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        chromaticity_diagram(out),
        lab_slice(out),
        gamma_ramp(out),
        weber_fechner(out),
    ]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", nargs="?", default="out/color")
    for written in render(parser.parse_args().out_dir):
        print(f"wrote {written}")
