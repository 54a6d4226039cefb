"""Scene data packed into GPU buffers: numpy structured dtypes that follow WGSL layout.

WGSL's host-shareable layout rules (WGSL spec, "Memory Layout"): ``vec3<f32>`` has size
12 but alignment 16, so a scalar may fill the 4 bytes after it; ``mat4x4<f32>`` is four
column vectors (column-major); a struct's size is rounded up to its largest member
alignment, which is the array stride in ``array<Struct>``. Each dtype here names its
WGSL struct; ``tests/gpu/test_packing.py`` checks the offsets and strides against the
real WGSL by round-tripping packed values through a compute shader.

Both GPU backends pack through this module, so a layout change happens in one place.

Camera-relative coordinates: every ``pack_*`` function that writes a position takes an
``origin`` (float64 [3], default the world origin), subtracted in float64 before the
cast, so the GPU works in ``gpu_from_world = translate(-origin)``. Passing the camera's
eye keeps float32 precise near the viewer however far the scene lies from the world
origin (a sphere at 1e5 units has a float32 spacing of 0.008 in world space, but 1e-7
at 3 units from the eye). Lighting only uses differences of positions, so it is
unchanged.
"""

from __future__ import annotations

import numpy as np

from .. import camera
from ..lighting import safe_normalize
from ..mesh import DrawData
from ..scene import (
    AmbientLight,
    DirectionalLight,
    Material,
    PointLight,
    Scene,
    SpotLight,
)
from ..shading import flat_samples

#: ``Light.kind`` values; mirror the LIGHT_* constants in ``wgsl/common/lighting.wgsl``.
LIGHT_KIND = {"ambient": 0, "directional": 1, "point": 2, "spot": 3}
#: ``Material.model`` values; mirror MODEL_PHONG / MODEL_BLINN / MODEL_COOK_TORRANCE /
#: MODEL_UNLIT in common/lighting.wgsl.
MODEL = {"phong": 0, "blinn": 1, "cook_torrance": 2, "unlit": 3}

#: ``struct Light`` in wgsl/common/lighting.wgsl (64 bytes).
LIGHT_DTYPE = np.dtype(
    {
        "names": [
            "position",
            "kind",
            "direction",
            "cos_cutoff",
            "intensity",
            "exponent",
            "attenuation",
            "_pad",
        ],
        "formats": ["3<f4", "<u4", "3<f4", "<f4", "3<f4", "<f4", "3<f4", "<f4"],
        "offsets": [0, 12, 16, 28, 32, 44, 48, 60],
        "itemsize": 64,
    }
)

#: ``struct Material`` in wgsl/common/lighting.wgsl (64 bytes: the Cook-Torrance
#: roughness and metallic, then padding to the struct's 16-byte alignment).
MATERIAL_DTYPE = np.dtype(
    {
        "names": [
            "ka",
            "shininess",
            "kd",
            "model",
            "ks",
            "vertex_colors",
            "roughness",
            "metallic",
            "_pad",
        ],
        "formats": ["3<f4", "<f4", "3<f4", "<u4", "3<f4", "<u4", "<f4", "<f4", "2<f4"],
        "offsets": [0, 12, 16, 28, 32, 44, 48, 52, 56],
        "itemsize": 64,
    }
)

#: ``struct Frame`` (per-frame camera uniforms) in wgsl/common/camera.wgsl (176 bytes).
#: Matrices are stored column-major: ``clip_from_world[c]`` is column ``c``.
FRAME_DTYPE = np.dtype(
    {
        "names": [
            "clip_from_world",
            "eye",
            "orthographic",
            "view_dir",
            "n_lights",
            "viewport",
            "gpu_from_clip",
        ],
        "formats": ["(4,4)<f4", "3<f4", "<u4", "3<f4", "<u4", "2<f4", "(4,4)<f4"],
        "offsets": [0, 64, 76, 80, 92, 96, 112],
        "itemsize": 176,
    }
)

#: One vertex of an indexed draw (Gouraud and Phong): a vertex buffer, not a WGSL
#: struct, so only the attribute formats' 4-byte alignment applies (40 bytes).
VERTEX_DTYPE = np.dtype(
    {
        "names": ["position", "normal", "color", "material"],
        "formats": ["3<f4", "3<f4", "3<f4", "<u4"],
        "offsets": [0, 12, 24, 36],
        "itemsize": 40,
    }
)

#: One vertex of the de-indexed flat draw: every corner of a face carries that face's
#: sample point, face normal and sample colour, so any provoking vertex gives the face
#: colour (52 bytes).
FLAT_VERTEX_DTYPE = np.dtype(
    {
        "names": ["position", "sample_point", "face_normal", "color", "material"],
        "formats": ["3<f4", "3<f4", "3<f4", "3<f4", "<u4"],
        "offsets": [0, 12, 24, 36, 48],
        "itemsize": 52,
    }
)

#: wgpu vertex formats for the dtype fields above.
_VERTEX_FORMATS = {
    np.dtype("3<f4"): "float32x3",
    np.dtype("<u4"): "uint32",
    np.dtype("2<f4"): "float32x2",
    np.dtype("<f4"): "float32",
}


def vertex_buffer_layout(dtype: np.dtype, first_location: int = 0) -> dict:
    """A wgpu ``GPUVertexBufferLayout`` dict for a vertex dtype: field ``k`` (in
    offset order) is ``@location(first_location + k)``."""
    names = sorted(dtype.names, key=lambda n: dtype.fields[n][1])
    attributes = [
        {
            "format": _VERTEX_FORMATS[dtype.fields[name][0]],
            "offset": dtype.fields[name][1],
            "shader_location": first_location + k,
        }
        for k, name in enumerate(names)
    ]
    return {
        "array_stride": dtype.itemsize,
        "step_mode": "vertex",
        "attributes": attributes,
    }


def _origin(origin) -> np.ndarray:
    return np.zeros(3) if origin is None else np.asarray(origin, np.float64)


def pack_lights(lights, origin=None) -> np.ndarray:
    """``LIGHT_DTYPE [max(1, n)]``: one element per light, in the scene's order;
    positions relative to ``origin``.

    Directions are normalised here, in float64, as ``lighting.shade`` does before it
    uses them; ``cos_cutoff = cos(radians(cutoff_deg))`` likewise. An empty list packs
    one zero ambient light (a GPU buffer cannot be empty); pass ``len(lights)`` as the
    light count.
    """
    out = np.zeros(max(1, len(lights)), LIGHT_DTYPE)
    for i, light in enumerate(lights):
        rec = out[i]
        rec["kind"] = LIGHT_KIND[light.kind]
        rec["intensity"] = light.intensity
        if isinstance(light, AmbientLight):
            continue
        if isinstance(light, DirectionalLight):
            rec["position"] = safe_normalize(np.asarray(light.direction))
        elif isinstance(light, (PointLight, SpotLight)):
            rec["position"] = np.asarray(light.position) - _origin(origin)
            rec["attenuation"] = light.attenuation
        if isinstance(light, SpotLight):
            rec["direction"] = safe_normalize(np.asarray(light.direction))
            rec["cos_cutoff"] = np.cos(np.radians(light.cutoff_deg))
            rec["exponent"] = light.exponent
    return out


def pack_materials(materials: tuple[Material, ...]) -> np.ndarray:
    """``MATERIAL_DTYPE [max(1, n)]`` in object order (``DrawData.materials``); no
    materials packs one default :class:`~gpu_shading.scene.Material`, as
    ``lighting.MaterialArrays.table`` does."""
    materials = tuple(materials) or (Material(),)
    out = np.zeros(len(materials), MATERIAL_DTYPE)
    for i, m in enumerate(materials):
        out[i]["ka"] = m.ka
        out[i]["kd"] = m.kd
        out[i]["ks"] = m.ks
        out[i]["shininess"] = m.shininess
        out[i]["model"] = MODEL[m.model]
        out[i]["vertex_colors"] = int(m.vertex_colors is True)  # prepared: a bool
        out[i]["roughness"] = m.roughness
        out[i]["metallic"] = m.metallic
    return out


def pad_rows(table: np.ndarray, n: int) -> np.ndarray:
    """``table`` (a structured array of at most ``n`` rows) with zero rows after it
    up to ``n``: a uniform buffer holds a fixed-size array."""
    out = np.zeros(n, table.dtype)
    out[: len(table)] = table
    return out


def clip_from_gpu(scene: Scene, origin=None) -> np.ndarray:
    """``clip_from_world @ translate(origin)`` in float64 [4, 4]: the camera matrix
    for positions uploaded relative to ``origin`` (both GPU backends)."""
    W, H = scene.output.width, scene.output.height
    world_from_gpu = np.eye(4)
    world_from_gpu[:3, 3] = _origin(origin)
    return camera.clip_from_world(scene.camera, W, H) @ world_from_gpu


def pack_frame(
    scene: Scene, origin=None, n_lights: int | None = None, clip_from=None
) -> np.ndarray:
    """``FRAME_DTYPE [1]``: the camera matrix ``clip_from_gpu = clip_from_world @
    translate(origin)`` (float64 product, then cast; the field keeps the name
    ``clip_from_world``), the eye relative to ``origin``, the orthographic flag with
    its constant view direction, the light count (``n_lights``: the length of the
    packed light array, default ``len(scene.lights)``), the viewport size in pixels
    and the inverse matrix ``gpu_from_clip`` (inverted in float64). ``clip_from``:
    ``clip_from_gpu(scene, origin)`` where the caller has it already."""
    W, H = scene.output.width, scene.output.height
    out = np.zeros(1, FRAME_DTYPE)
    m = clip_from_gpu(scene, origin) if clip_from is None else clip_from
    out["clip_from_world"][0] = m.T  # row c of the transpose = column c
    out["gpu_from_clip"][0] = np.linalg.inv(m).T
    out["eye"] = np.asarray(scene.camera.eye) - _origin(origin)
    out["orthographic"] = int(scene.camera.projection == "orthographic")
    out["view_dir"] = camera.view_direction(scene.camera)
    out["n_lights"] = len(scene.lights) if n_lights is None else n_lights
    out["viewport"] = (W, H)
    return out


def pack_vertices(draw: DrawData, origin=None) -> np.ndarray:
    """``VERTEX_DTYPE [N]`` from the shared world-space draw data, positions relative
    to ``origin``."""
    out = np.zeros(len(draw.positions), VERTEX_DTYPE)
    out["position"] = draw.positions - _origin(origin)
    out["normal"] = draw.normals
    out["color"] = draw.colors
    out["material"] = draw.vertex_material
    return out


def pack_indices(draw: DrawData) -> np.ndarray:
    """``uint32 [3 M]``: the faces, flattened."""
    return np.ascontiguousarray(draw.faces, dtype=np.uint32).ravel()


def pack_flat_vertices(
    draw: DrawData, flat_sample: str = "centroid", origin=None
) -> np.ndarray:
    """``FLAT_VERTEX_DTYPE [3 M]``: vertex ``3 f + k`` is corner ``k`` of face ``f``,
    carrying the face's sample point (``centroid``: mean of the corners, in float64;
    ``first_vertex``: corner 0), its unit geometric normal and its sample colour, as
    the oracle's flat shading uses them; positions relative to ``origin``."""
    fv = draw.faces
    out = np.zeros(3 * len(fv), FLAT_VERTEX_DTYPE)
    if len(fv) == 0:
        return out
    P, C = flat_samples(draw.positions, draw.colors, fv, flat_sample)
    o = _origin(origin)
    out["position"] = draw.positions[fv.ravel()] - o
    out["sample_point"] = np.repeat(P - o, 3, axis=0)
    out["face_normal"] = np.repeat(draw.face_normals, 3, axis=0)
    out["color"] = np.repeat(C, 3, axis=0)
    out["material"] = np.repeat(draw.face_material, 3)
    return out


__all__ = [
    "FLAT_VERTEX_DTYPE",
    "FRAME_DTYPE",
    "LIGHT_DTYPE",
    "LIGHT_KIND",
    "MATERIAL_DTYPE",
    "MODEL",
    "VERTEX_DTYPE",
    "clip_from_gpu",
    "pack_flat_vertices",
    "pack_frame",
    "pack_indices",
    "pack_lights",
    "pack_materials",
    "pack_vertices",
    "vertex_buffer_layout",
]
