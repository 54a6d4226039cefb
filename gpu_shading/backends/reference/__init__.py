"""The oracle (``backend="reference"``): a float64 numpy rasterizer and shader.

Raster rules (shared with the compute backend, which implements them independently;
every value that decides which triangle a pixel shows is defined to the bit, so that
``rule="exact"`` there picks the same triangle on every pixel):

1. Transform: positions relative to the eye, ``p = f32(P - eye)`` (float64
   difference, rounded to float32), and ``M = f32(clip_from_world @ translate(eye))``
   (float64 product, rounded). Each clip coordinate is
   ``((M_j0 p_x + M_j1 p_y) + M_j2 p_z) + M_j3`` in float64, in that order, rounded to
   float32. A product of two float32 values is exact in float64, so whether an
   implementation fuses a multiply with the add does not change the result.
2. Triangles entirely outside one frustum plane are dropped. Triangles crossing the near
   plane (``z >= 0``), the far plane (``z <= w``) or the guard band (``|x| <= G_x w``,
   ``|y| <= G_y w``, ``G = f32(1 + 2 GUARD_PX / size)``, :data:`GUARD_PX` pixels
   beyond the viewport) are clipped in clip space (Sutherland-Hodgman), so no
   division by ``w <= 0`` ever happens, and the polygon is fanned into triangles from
   its first vertex. Plane distances are float64 sums of exact terms (exact signs);
   against each plane in turn, a crossing point is ``v_i + t (v_j - v_i)`` with
   ``t = d_i / (d_i - d_j)`` in float64, rounded to float32. Each new vertex carries
   its barycentric coordinates in the original triangle.
3. Viewport: ``x_win = (x/w + 1) W / 2``, ``y_win = (1 - y/w) H / 2`` (row 0 on top);
   pixel ``(i, j)`` has its centre at ``(i + 0.5, j + 0.5)``.
4. Snapping: ``X = floor(x_win * 256 + 0.5)`` -- an 8-bit sub-pixel grid
   (:data:`SUBPIXEL_BITS`), int64 -- as the exact floor of the rational value of the
   float32 ``x``, ``w`` (found from a float64 candidate and one exact test each way,
   so it does not depend on how a division rounds).
5. Edge functions ``E_ab(p) = (X_b - X_a)(p_y - Y_a) - (Y_b - Y_a)(p_x - X_a)``,
   exact in int64 (|coordinates| < 2^23, products < 2^48). Front faces are
   counter-clockwise in NDC, i.e. have a negative signed area in window coordinates;
   triangles are reordered to positive area before the inside test. Zero-area
   triangles produce nothing.
6. Top-left rule: a pixel centre with ``E = 0`` belongs to the triangle only if that
   edge is a top edge (``dy == 0 and dx > 0``) or a left edge (``dy < 0``).
7. Depth: each vertex has the fixed-point depth ``Z = floor(2^28 z / w)`` clamped to
   ``[0, 2^28]`` (exact, as in rule 4; :data:`~.raster.DEPTH_BITS`); a pixel centre
   inside has ``D = floor((E_0 Z_0 + E_1 Z_1 + E_2 Z_2) / A)``, ``E_k`` the edge
   function opposite vertex k and ``A`` twice the area, in exact integer arithmetic
   (the screen-space interpolation of z_ndc, which is affine on screen; a triangle of
   constant depth has exactly that depth, so coplanar triangles of one depth tie).
   The smaller ``D`` wins; ties go to the lower triangle index (then the lower fan
   index of a clipped one). The G-buffer's depth is ``D / 2^28``.

Shading (lecture 6.4): flat (face normal at the centroid or first vertex), Gouraud
(lighting at the vertices, colours interpolated) or Phong (position and normal
interpolated, normal renormalised, lighting per pixel), with perspective-correct or
screen-space (the lecture's scanline) interpolation.
"""

from __future__ import annotations

import time

from ... import color
from ...frame import OUTPUTS, RenderResult
from ...limits import check_output, check_reference_triangles, check_reference_work
from ...mesh import DrawData, prepare, scene_triangles
from ...raster import (
    BATCH_PIXELS,
    clip_triangles,
    gbuffer,
    orient,
    rasterize,
    setup,
    signed_area,
    snap,
)
from ...scene import Scene
from ..prepared import PreparedMeshes
from .shade import shade_gbuffer, view_vectors


def render(scene: Scene, draw: DrawData | None = None) -> RenderResult:
    """Render a scene with the float64 oracle (every output: the G-buffer and the
    linear colour come with the rasterization at no extra cost)."""
    timings = {}
    t0 = time.perf_counter()
    if draw is None:
        draw = prepare(scene)
    t1 = time.perf_counter()
    gb = gbuffer(draw, scene)
    t2 = time.perf_counter()
    linear = shade_gbuffer(draw, scene, gb)
    image = color.apply_lut(linear, color.gamma_lut(scene.output.gamma))
    t3 = time.perf_counter()
    timings.update(prepare=t1 - t0, raster=t2 - t1, shade=t3 - t2)
    return RenderResult(
        linear=linear, image=image, gbuffer=gb, backend="reference", timings=timings
    )


class Backend:
    """The oracle behind :class:`gpu_shading.Renderer`: keeps prepared meshes."""

    name = "reference"
    outputs = OUTPUTS

    def __init__(self) -> None:
        self._meshes = PreparedMeshes()

    def prepare(self, scene: Scene) -> DrawData:
        """The scene's draw data, prepared now (files read, normals) and kept for
        its next frame."""
        # Work that cannot finish in reasonable time or memory is refused up front
        # (the triangles counted from the files before a mesh is prepared).
        check_output(scene.output.width, scene.output.height, self.name, scene.source)
        return self._meshes.get(
            scene,
            before=lambda: check_reference_triangles(
                scene_triangles(scene), scene.source
            ),
        )

    def warm(self, scene: Scene) -> None:
        """Nothing to make ahead: the oracle keeps no device state."""

    def render(self, scene: Scene, outputs=OUTPUTS) -> RenderResult:
        draw = self.prepare(scene)
        check_reference_work(draw, scene)
        return render(scene, draw)

    def compilations(self, scene: Scene | None = None) -> list:
        return []  # compiles nothing


__all__ = [
    "BATCH_PIXELS",
    "Backend",
    "clip_triangles",
    "gbuffer",
    "orient",
    "rasterize",
    "render",
    "setup",
    "shade_gbuffer",
    "signed_area",
    "snap",
    "view_vectors",
]
