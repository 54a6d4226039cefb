"""Perception (lecture 6.4): Mach bands measured on flat, Gouraud and Phong shading.

The eye exaggerates changes of intensity: where the luminance profile has a jump (a
C0 discontinuity) or a kink (a C1 discontinuity), we see a bright band on one side
and a dark band on the other, *Mach bands*. Flat shading puts a jump at every polygon
edge, Gouraud shading a kink (its colour is continuous, its slope is not), Phong
shading interpolates the normal and leaves only a much weaker kink. So the lecture's
ordering, flat strongest, Gouraud next, Phong weakest, is a statement about these
discontinuities, and this module measures them on rendered images:

1. :func:`mach_band_scene` -- a faceted cylinder (``sections`` flat sides, radial
   vertex normals) seen side-on through an orthographic camera, lit by one
   directional light, diffuse only (``ka = ks = 0``).
2. :func:`measure` renders it with :func:`gpu_shading.render` (any backend), takes
   the relative luminance ``Y`` (CIE Y of the linear image) along the middle
   scanline, locates the vertical polygon edges from the geometry (each pixel is
   labelled with its cylinder side from the G-buffer's ``triangle_id``, which must
   agree with the geometry), and reports at every interior edge

   - the jump in value (C0): both sides' profiles are fitted with a cubic and
     extrapolated to the edge, ``c0 = Y_right(x_e) - Y_left(x_e)``;
   - the jump in slope (C1): ``c1 = Y'_right(x_e) - Y'_left(x_e)``, per unit of
     ``x / r`` (screen distance over the cylinder's screen radius), so the number
     does not depend on the image size;
   - the Mach bands that a lateral-inhibition model of the retina predicts there
     (:class:`LateralInhibition`, a difference of Gaussians).

References: F. Ratliff, *Mach Bands: Quantitative Studies on Neural Networks in the
Retina*, Holden-Day, 1965; R. W. Rodieck, "Quantitative analysis of cat retinal
ganglion cell response to visual stimuli", Vision Research 5, 1965; C. Enroth-Cugell
and J. G. Robson, "The contrast sensitivity of retinal ganglion cells of the cat",
J. Physiol. 187, 1966; Foley, van Dam, Feiner, Hughes, *Computer Graphics: Principles
and Practice*, 2nd ed., section 16.2 (Mach banding in polygon mesh shading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import camera as camera_mod
from . import color
from .api import render
from .scene import (
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)

#: Each side of an edge is fitted (a cubic) over at most this many pixels ...
FIT_PX = 16
#: ... and needs at least this many, or the edge is not measured.
MIN_FIT_PX = 8


def relative_luminance(rgb) -> np.ndarray:
    """Relative luminance: the CIE Y of linear sRGB, ``rgb_to_xyz(rgb)[..., 1]``
    (about ``0.2126 R + 0.7152 G + 0.0722 B``, ITU-R BT.709).

    ``rgb``: float ``[..., 3]`` linear (not gamma-encoded); returns float64 ``[...]``.
    White (1, 1, 1) has Y = 1. ValueError for a last axis other than 3.

    >>> round(float(relative_luminance([1.0, 1.0, 1.0])), 12)
    1.0
    """
    return color.rgb_to_xyz(rgb)[..., 1]


# --------------------------------------------------------------------------- the eye


def _gaussian(sigma: float, radius: int) -> np.ndarray:
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-0.5 * (x / sigma) ** 2)
    return g / g.sum()


@dataclass(frozen=True)
class LateralInhibition:
    """A one-dimensional difference-of-Gaussians model of the retina's lateral
    inhibition (Ratliff 1965; the DoG receptive field of Rodieck 1965 and
    Enroth-Cugell & Robson 1966).

    Each receptor's response is its excitatory centre, a Gaussian of
    ``sigma_center_px``, minus ``surround_weight`` times the inhibitory surround, a
    wider Gaussian of ``sigma_surround_px``, scaled by ``1 / (1 - surround_weight)``
    so that a uniform field (and any linear ramp) is reproduced exactly::

        R = (G_c - k G_s) * Y / (1 - k)

    The defaults (centre 1.5 px, surround 4 times wider, surround weight 0.5) are a
    choice, not a fit: a pixel is roughly a minute of arc on a screen seen from
    arm's length, and measured receptive fields of retinal ganglion cells have a
    surround several times wider than the centre (Enroth-Cugell & Robson 1966).
    The *band* signal is the response minus what the centre alone reports,
    ``D = R - G_c * Y = k / (1 - k) (G_c - G_s) * Y``: the optical blur of a
    step is not a band, and ``D = 0`` on any linear stretch of the profile.
    """

    sigma_center_px: float = 1.5
    sigma_surround_px: float = 6.0
    surround_weight: float = 0.5

    def __post_init__(self):
        if not (0.0 < self.sigma_center_px < self.sigma_surround_px):
            raise ValueError(
                f"sigma_center_px = {self.sigma_center_px}, sigma_surround_px = "
                f"{self.sigma_surround_px}: need 0 < sigma_center_px < "
                "sigma_surround_px"
            )
        if not (0.0 <= self.surround_weight < 1.0):
            raise ValueError(
                f"surround_weight = {self.surround_weight}: must be in [0, 1)"
            )

    @property
    def radius_px(self) -> int:
        """Half-width of the sampled kernels: 4 surround sigmas."""
        return int(math.ceil(4.0 * self.sigma_surround_px))

    def kernel(self) -> np.ndarray:
        """The DoG kernel ``float64 [2 radius + 1]``; its samples sum to 1."""
        r, k = self.radius_px, self.surround_weight
        gc = _gaussian(self.sigma_center_px, r)
        gs = _gaussian(self.sigma_surround_px, r)
        return (gc - k * gs) / (1.0 - k)

    def _convolve(self, profile: np.ndarray, kernel: np.ndarray) -> np.ndarray:
        r = self.radius_px
        # Extend the profile by its end values (a uniform field beyond the image),
        # so the output has the input's length and no zeros leak in at the borders.
        padded = np.pad(np.asarray(profile, np.float64), r, mode="edge")
        return np.convolve(padded, kernel, mode="valid")

    def centre(self, profile) -> np.ndarray:
        """The excitatory centre alone, ``G_c * Y``: ``float64 [n]``."""
        return self._convolve(profile, _gaussian(self.sigma_center_px, self.radius_px))

    def response(self, profile) -> np.ndarray:
        """The DoG response ``R`` to a luminance profile ``float [n]``: float64 [n]."""
        return self._convolve(profile, self.kernel())

    def band(self, profile) -> np.ndarray:
        """The band signal ``D = R - G_c * Y``: ``float64 [n]``; > 0 where the model
        sees the profile brighter than it is, < 0 where darker."""
        return self.response(profile) - self.centre(profile)


def step_band_peak(step: float, model: LateralInhibition) -> float:
    """The largest ``D`` next to an ideal (continuous, unsampled) step of height
    ``step``: ``k / (1 - k) * step * max_x (Phi(x / s_c) - Phi(x / s_s))``, with Phi the
    standard normal CDF. The maximum lies where the two Gaussians cross,
    ``x^2 = 2 ln(s_s / s_c) / (1 / s_c^2 - 1 / s_s^2)``."""
    sc, ss, k = model.sigma_center_px, model.sigma_surround_px, model.surround_weight
    x = math.sqrt(2.0 * math.log(ss / sc) / (1.0 / sc**2 - 1.0 / ss**2))

    def phi(t):
        return 0.5 * (1.0 + math.erf(t / math.sqrt(2.0)))

    return k / (1.0 - k) * abs(step) * (phi(x / sc) - phi(x / ss))


def kink_band_peak(slope_jump_per_px: float, model: LateralInhibition) -> float:
    """``|D|`` at an ideal kink, where the slope changes by ``slope_jump_per_px``
    (luminance per pixel): ``k / (1 - k) * |c| / 2 * sqrt(2 / pi) (s_s - s_c)``, from
    ``(G_s * |x|)(0) = s sqrt(2 / pi)``. A kink that bends down (c < 0, a ridge)
    makes a bright band (D > 0), one that bends up a dark band."""
    sc, ss, k = model.sigma_center_px, model.sigma_surround_px, model.surround_weight
    gain = k / (1.0 - k)
    return gain * 0.5 * abs(slope_jump_per_px) * math.sqrt(2.0 / math.pi) * (ss - sc)


# --------------------------------------------------------------------------- the scene


@dataclass(frozen=True)
class MachBandSetup:
    """The measured scene and the geometry the measurement needs.

    ``sections`` flat sides; side ``j`` spans the angles ``[phi[j], phi[j + 1]]``
    around the axis (``phi = (j - 1/2) 2 pi / sections``, so side 0 faces the
    camera); its triangles are ``2 j`` and ``2 j + 1``. A point at angle ``phi`` has
    world ``x = radius sin(phi)``, ``z = radius cos(phi)``.
    """

    scene: Scene
    sections: int
    radius: float
    light_deg: float
    kd: tuple[float, float, float]

    def vertex_angles(self) -> np.ndarray:
        """Angles of the vertical edges, radians: float64 [sections]."""
        j = np.arange(self.sections, dtype=np.float64)
        return (j - 0.5) * 2.0 * np.pi / self.sections

    def face_angles(self) -> np.ndarray:
        """Angles of the sides' normals, radians: float64 [sections]."""
        return np.arange(self.sections, dtype=np.float64) * 2.0 * np.pi / self.sections

    def diffuse_luminance(self, angles) -> np.ndarray:
        """``Y(k_d) max(N.L, 0)`` for radial normals at ``angles`` (radians)."""
        cos = np.cos(np.asarray(angles, np.float64) - math.radians(self.light_deg))
        return float(relative_luminance(self.kd)) * np.maximum(cos, 0.0)

    def window_x(self, points) -> np.ndarray:
        """Window x (pixels, 0 at the left border) of world points ``[..., 3]``."""
        out = self.scene.output
        clip_from_world = camera_mod.clip_from_world(
            self.scene.camera, out.width, out.height
        )
        p = np.asarray(points, np.float64)
        clip = p @ clip_from_world[:3, :3].T + clip_from_world[:3, 3]
        w = p @ clip_from_world[3, :3] + clip_from_world[3, 3]
        return (clip[..., 0] / w + 1.0) * 0.5 * out.width

    def edge_points(self) -> np.ndarray:
        """World positions of the vertical edges at y = 0: float64 [sections, 3]."""
        phi = self.vertex_angles()
        zero = np.zeros_like(phi)
        return self.radius * np.stack([np.sin(phi), zero, np.cos(phi)], axis=-1)

    def front_sides(self) -> np.ndarray:
        """Sides facing the camera (normal z > 0), left to right: int64 [k]."""
        theta = self.face_angles()
        front = np.nonzero(np.cos(theta) > 1e-9)[0]
        return front[np.argsort(np.sin(theta[front]))]

    def interior_edges(self) -> np.ndarray:
        """Edges between two front sides, left to right: int64 [k - 1]; edge ``j``
        has side ``j - 1`` on its left and side ``j`` on its right."""
        return self.front_sides()[1:].astype(np.int64)

    def side_at(self, x_px) -> np.ndarray:
        """The side whose span contains window x ``x_px`` (-1 off the cylinder):
        int64, the shape of ``x_px``. The sides' spans run between the projected
        edges, so the silhouette is the polygon's, not the circle's."""
        x = np.asarray(x_px, np.float64)
        front = self.front_sides()
        x_v = self.window_x(self.edge_points())
        lo, hi = x_v[front], x_v[(front + 1) % self.sections]
        k = np.searchsorted(lo, x, side="right") - 1
        ok = (k >= 0) & (x < hi[np.clip(k, 0, len(hi) - 1)])
        return np.where(ok, front[np.clip(k, 0, len(front) - 1)], -1)

    @property
    def centre_px(self) -> float:
        """Window x of the cylinder's axis."""
        return float(self.window_x([0.0, 0.0, 0.0]))

    @property
    def radius_px(self) -> float:
        """The cylinder's radius in pixels."""
        return float(self.window_x([self.radius, 0.0, 0.0])) - self.centre_px


def faceted_cylinder(sections: int, radius: float, height: float) -> MeshSpec:
    """An open cylinder around the y axis with ``sections`` flat sides and radial
    vertex normals (use the object's ``normals="file"``).

    Vertex ``j`` (bottom) and ``sections + j`` (top) lie at the angle
    ``(j - 1/2) 2 pi / sections``; side ``j`` is the quad between angles ``j`` and
    ``j + 1``, as triangles ``2 j`` and ``2 j + 1``, counter-clockwise from outside.
    """
    if not (isinstance(sections, int) and sections >= 3):
        raise ValueError(f"sections = {sections!r}: must be an integer >= 3")
    phi = (np.arange(sections) - 0.5) * 2.0 * np.pi / sections
    s, c = np.sin(phi), np.cos(phi)
    bottom = np.stack([radius * s, np.full(sections, -height / 2), radius * c], 1)
    top = bottom + [0.0, height, 0.0]
    normal = np.stack([s, np.zeros(sections), c], 1)
    j = np.arange(sections)
    b0, b1, t0, t1 = j, (j + 1) % sections, sections + j, sections + (j + 1) % sections
    tris = np.stack([np.stack([b0, b1, t1], 1), np.stack([b0, t1, t0], 1)], 1).reshape(
        -1, 3
    )

    def rows(a):
        return tuple(tuple(float(x) for x in r) for r in a)

    params = {
        "positions": rows(np.concatenate([bottom, top])),
        "normals": rows(np.concatenate([normal, normal])),
        "indices": tuple(tuple(int(x) for x in r) for r in tris),
    }
    return MeshSpec("triangles", tuple(sorted(params.items())))


def mach_band_scene(
    sections: int = 12,
    width: int = 512,
    height: int = 64,
    light_deg: float = -10.0,
    kd: tuple[float, float, float] = (0.9, 0.8, 0.6),
) -> MachBandSetup:
    """A ``sections``-sided cylinder of radius 1 seen side-on, filling ~91 % of the
    image width; orthographic camera on +z, axis vertical, taller than the view.

    One directional light in the xz-plane, ``light_deg`` from the view direction
    (negative: from the left), white; material ``kd`` with ``ka = ks = 0``.
    Output gamma is sRGB (``linear`` is what is measured).
    """
    if width < 64 or height < 1:
        raise ValueError(f"size = ({width}, {height}): need width >= 64, height >= 1")
    radius = 1.0
    view_width = 2.2 * radius
    a = math.radians(light_deg)
    scene = Scene(
        camera=Camera(
            eye=(0.0, 0.0, 10.0),
            target=(0.0, 0.0, 0.0),
            up=(0.0, 1.0, 0.0),
            projection="orthographic",
            height=view_width * height / width,
            near=1.0,
            far=20.0,
        ),
        lights=(DirectionalLight((math.sin(a), 0.0, math.cos(a)), (1.0, 1.0, 1.0)),),
        objects=(
            Object(
                mesh=faceted_cylinder(sections, radius, 2.0 * view_width),
                material=Material(ka=0.0, kd=kd, ks=0.0),
                normals="file",
                name="faceted cylinder",
            ),
        ),
        shading=Shading(mode="flat"),
        output=Output(width=width, height=height, gamma="srgb"),
        source="<mach_band_scene>",
    )
    return MachBandSetup(scene, sections, radius, light_deg, tuple(map(float, kd)))


# --------------------------------------------------------------------------- measuring


@dataclass(frozen=True)
class MachBands:
    """What :func:`measure` found for one shading mode.

    Profiles along the scanline (``n`` = image width): ``x_px`` float64 [n] pixel
    centres; ``luminance`` float64 [n] relative luminance Y; ``response`` float64 [n]
    the DoG response R; ``band`` float64 [n] the band signal D; ``side`` int64 [n]
    the cylinder side seen at each pixel (-1: background). ``strip``: uint8 [h, n, 3]
    the rendered (gamma-encoded) image.

    Per measured edge (``m`` interior edges): ``edges_px`` float64 [m] window x;
    ``c0`` float64 [m] jump in Y; ``c1`` float64 [m] jump in dY / d(x / r);
    ``overshoot``, ``undershoot`` float64 [m] the largest ``D`` and ``-D`` (0 when
    there is none) within ``band_window_px`` of the edge: a bright and a dark band.
    """

    mode: str
    backend: str
    model: LateralInhibition
    x_px: np.ndarray
    luminance: np.ndarray
    response: np.ndarray
    band: np.ndarray
    side: np.ndarray
    strip: np.ndarray
    edges_px: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    overshoot: np.ndarray
    undershoot: np.ndarray
    band_window_px: float
    radius_px: float
    left_side: np.ndarray = field(repr=False)
    right_side: np.ndarray = field(repr=False)

    @property
    def max_c0(self) -> float:
        """Largest ``|c0|`` over the measured edges."""
        return float(np.max(np.abs(self.c0)))

    @property
    def max_c1(self) -> float:
        """Largest ``|c1|`` over the measured edges."""
        return float(np.max(np.abs(self.c1)))

    @property
    def max_band(self) -> float:
        """Largest over- or undershoot over the measured edges."""
        return float(max(self.overshoot.max(), self.undershoot.max()))


def _fit_at(u: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Value and slope at u = 0 of the least-squares cubic through (u, y).

    A cubic, not a line: Phong's profile is curved within a side, and a lower degree
    reads part of that curvature as a jump in slope (a quadratic over 24 px was 2 %
    off the analytic Phong value)."""
    a3, a2, a1, a0 = np.polyfit(u, y, 3)
    return float(a0), float(a1)


def measure(
    mode: str,
    backend: str = "reference",
    setup: MachBandSetup | None = None,
    model: LateralInhibition | None = None,
    row: int | None = None,
) -> MachBands:
    """Render the Mach-band scene in shading ``mode`` and measure its edges.

    ``backend``: any of :func:`gpu_shading.available_backends`; ``setup``: from
    :func:`mach_band_scene` (default arguments when None); ``model``: the eye
    (:class:`LateralInhibition` defaults when None); ``row``: the scanline (the
    middle one when None).

    An edge is measured when the band window (3 surround sigmas) plus the kernel's
    radius around it lies on the cylinder, and each side shows at least
    :data:`MIN_FIT_PX` pixels; each side is fitted over at most :data:`FIT_PX`.

    Raises ``ValueError`` if the G-buffer's triangles disagree with the geometric
    edges (a pixel more than one pixel away from its side's span).
    """
    setup = setup or mach_band_scene()
    model = model or LateralInhibition()
    out = setup.scene.output
    row = out.height // 2 if row is None else row
    if not (0 <= row < out.height):
        raise ValueError(f"row = {row}: must be in [0, {out.height})")
    result = render(setup.scene, backend=backend, shading=mode)
    Y = relative_luminance(np.asarray(result.linear, np.float64)[row])
    x = np.arange(out.width, dtype=np.float64) + 0.5
    r_px = setup.radius_px

    # Sides seen at each pixel centre, from the geometry: the front half's edges
    # project to x = r sin(phi); the pixel's side is the span it falls into.
    x_v = setup.window_x(setup.edge_points())
    geo_side = setup.side_at(x)
    side = geo_side
    gb = result.gbuffer
    if gb is not None:
        tid = np.asarray(gb.triangle_id)[row]
        side = np.where(tid >= 0, tid // 2, -1)
        # Where the G-buffer and the geometry disagree, the pixel centre must lie
        # within a pixel of an edge (the silhouette included): the raster rules
        # decide there.
        bad = np.nonzero(side != geo_side)[0]
        visible = np.unique(
            np.concatenate([setup.front_sides(), setup.front_sides() + 1])
        )
        near_x = x_v[visible % setup.sections]
        dist = np.abs(x[bad, None] - near_x[None, :]).min(axis=1, initial=np.inf)
        if np.any(dist > 1.0):
            i = int(bad[np.argmax(dist > 1.0)])
            raise ValueError(
                f"{backend}: pixel {i} of row {row} shows side {side[i]}, the "
                f"geometry says side {geo_side[i]}"
            )

    R = model.response(Y)
    D = model.band(Y)
    window = 3.0 * model.sigma_surround_px
    reach = window + model.radius_px
    on_object = geo_side >= 0
    edges, c0, c1, over, under, left_s, right_s = [], [], [], [], [], [], []
    for j in setup.interior_edges():
        xe = float(x_v[j])
        ls, rs = (j - 1) % setup.sections, j  # side j - 1 on the left, j on the right
        span = np.abs(x - xe) <= reach
        if not on_object[span].all() or span.sum() < 2 * reach:
            continue
        left = (side == ls) & (x < xe) & (x >= xe - FIT_PX)
        right = (side == rs) & (x > xe) & (x <= xe + FIT_PX)
        if left.sum() < MIN_FIT_PX or right.sum() < MIN_FIT_PX:
            continue
        vl, sl = _fit_at((x[left] - xe) / r_px, Y[left])
        vr, sr = _fit_at((x[right] - xe) / r_px, Y[right])
        near = np.abs(x - xe) <= window
        edges.append(xe)
        c0.append(vr - vl)
        c1.append(sr - sl)
        over.append(max(0.0, float(D[near].max())))
        under.append(max(0.0, float(-D[near].min())))
        left_s.append(ls)
        right_s.append(rs)
    if not edges:
        raise ValueError(
            f"no edge of the {setup.sections}-sided cylinder can be measured at "
            f"{out.width} px wide with this model: use fewer sections or a wider image"
        )
    return MachBands(
        mode=mode,
        backend=backend,
        model=model,
        x_px=x,
        luminance=Y,
        response=R,
        band=D,
        side=side,
        strip=np.asarray(result.image),
        edges_px=np.array(edges),
        c0=np.array(c0),
        c1=np.array(c1),
        overshoot=np.array(over),
        undershoot=np.array(under),
        band_window_px=window,
        radius_px=r_px,
        left_side=np.array(left_s, np.int64),
        right_side=np.array(right_s, np.int64),
    )


def measure_all(
    backend: str = "reference",
    setup: MachBandSetup | None = None,
    model: LateralInhibition | None = None,
) -> dict[str, MachBands]:
    """:func:`measure` for flat, Gouraud and Phong shading, in that order."""
    setup = setup or mach_band_scene()
    return {
        mode: measure(mode, backend, setup, model)
        for mode in ("flat", "gouraud", "phong")
    }


def table(results: dict[str, MachBands]) -> str:
    """A plain-text table of the largest numbers per mode."""
    lines = [
        f"{'mode':8s} {'edges':>5s} {'max|C0|':>9s} {'max|C1|':>9s} "
        f"{'overshoot':>9s} {'undershoot':>10s}",
    ]
    for mode, m in results.items():
        lines.append(
            f"{mode:8s} {len(m.edges_px):5d} {m.max_c0:9.4f} {m.max_c1:9.4f} "
            f"{m.overshoot.max():9.4f} {m.undershoot.max():10.4f}"
        )
    return "\n".join(lines)


__all__ = [
    "FIT_PX",
    "MIN_FIT_PX",
    "LateralInhibition",
    "MachBandSetup",
    "MachBands",
    "faceted_cylinder",
    "kink_band_peak",
    "mach_band_scene",
    "measure",
    "measure_all",
    "relative_luminance",
    "step_band_peak",
    "table",
]
