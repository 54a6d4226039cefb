"""The oracle's shading: a G-buffer lit as the scene's shading mode says (lecture 6.4),
in float64 with the formulas of :mod:`gpu_shading.lighting`."""

from __future__ import annotations

import numpy as np

from ... import camera, lighting
from ...frame import GBuffer
from ...mesh import DrawData
from ...scene import Scene
from ...shading import flat_samples


def view_vectors(scene: Scene, P: np.ndarray) -> np.ndarray:
    """Unit vectors towards the viewer at points P [..., 3]."""
    if scene.camera.projection == "orthographic":
        return np.broadcast_to(camera.view_direction(scene.camera), P.shape)
    return lighting.safe_normalize(np.asarray(scene.camera.eye) - P)


def shade_gbuffer(draw: DrawData, scene: Scene, gb: GBuffer) -> np.ndarray:
    """Linear RGB float64 [H, W, 3] for a G-buffer, shaded as the scene says."""
    H, W = gb.coverage.shape
    out = np.empty((H, W, 3))
    out[:] = np.clip(scene.output.background, 0.0, 1.0)
    if not gb.coverage.any():
        return out
    mats = lighting.MaterialArrays.table(draw.materials)
    use_vc = np.array([m.vertex_colors is True for m in draw.materials] or [False])
    face = gb.triangle_id[gb.coverage]
    B = gb.bary[gb.coverage]
    vidx = draw.faces[face]  # [p, 3]
    mode = scene.shading.mode

    def interp(a):
        return np.einsum("pk,pkj->pj", B, a[vidx])

    if mode.per_face:
        # One colour per face: lighting at the sample point with the face normal.
        faces_used, inv = np.unique(face, return_inverse=True)
        fv = draw.faces[faces_used]
        P, C = flat_samples(draw.positions, draw.colors, fv, scene.shading.flat_sample)
        m = draw.face_material[faces_used]
        col = lighting.shade(
            P,
            draw.face_normals[faces_used],
            view_vectors(scene, P),
            mats.take(m),
            scene.lights,
            C,
            use_vc[m],
        )
        out[gb.coverage] = col[inv.ravel()]
    elif mode.per_vertex:
        # Lighting at the vertices, colours interpolated.
        vm = draw.vertex_material
        vcol = lighting.shade(
            draw.positions,
            draw.normals,
            view_vectors(scene, draw.positions),
            mats.take(vm),
            scene.lights,
            draw.colors,
            use_vc[vm],
        )
        out[gb.coverage] = interp(vcol)
    else:
        # Phong: position, normal (renormalised), colour interpolated; light per pixel.
        P = interp(draw.positions)
        N = lighting.safe_normalize(interp(draw.normals))
        C = interp(draw.colors)
        m = draw.face_material[face]
        out[gb.coverage] = lighting.shade(
            P, N, view_vectors(scene, P), mats.take(m), scene.lights, C, use_vc[m]
        )
    return out
