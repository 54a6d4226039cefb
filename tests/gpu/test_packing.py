"""gpu_shading.gpu.packing: the dtypes agree with the WGSL structs, checked on the GPU.

Each struct is round-tripped: distinct values are packed into an ``array<Struct>`` of
three elements, a compute shader reads every member *by name* (so WGSL's own layout
rules place it) and writes its bits to an output array, and the test compares them with
the members as the dtype placed them. ``arrayLength`` on the same buffer reveals the
WGSL array stride, i.e. the struct size.
"""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import camera
from gpu_shading.gpu import packing
from gpu_shading.gpu.shaders import load, wgsl_source
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    PointLight,
    Scene,
    SpotLight,
)

from support.wgsl_compute import requires_gpu, run_compute

pytestmark = requires_gpu

N_ELEMENTS = 3


def _members(dtype: np.dtype):
    """(name, n_words) in offset order; each 4-byte word is written as one u32."""
    names = sorted(dtype.names, key=lambda n: dtype.fields[n][1])
    return [(n, dtype.fields[n][0].itemsize // 4) for n in names]


def _wgsl_component(name: str, dtype: np.dtype, k: int) -> str:
    """WGSL expression for word ``k`` of member ``name`` of ``s``, as a u32."""
    base = dtype.fields[name][0].base
    shape = dtype.fields[name][0].shape
    if shape == ():
        expr = f"s.{name}"
    elif len(shape) == 1:
        expr = f"s.{name}[{k}]"
    else:  # a matrix: the dtype holds it as [column][row], as WGSL indexes it
        expr = f"s.{name}[{k // shape[1]}][{k % shape[1]}]"
    return f"bitcast<u32>({expr})" if base.kind == "f" else f"u32({expr})"


def _roundtrip(struct: str, dtype: np.dtype, packed: np.ndarray, wgsl_file: str):
    """Returns (arrayLength seen by WGSL, the words WGSL read [n, words])."""
    members = _members(dtype)
    words = sum(n for _, n in members)
    body = []
    j = 0
    for name, n in members:
        for k in range(n):
            body.append(f"    out[base + {j}u] = {_wgsl_component(name, dtype, k)};")
            j += 1
    source = load(wgsl_file) + (
        f"""
@group(0) @binding(0) var<storage, read> items: array<{struct}>;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {{
    let i = gid.x;
    if (i == 0u) {{
        out[0] = arrayLength(&items);
    }}
    if (i >= arrayLength(&items)) {{
        return;
    }}
    let s = items[i];
    let base = 1u + i * {words}u;
"""
        + "\n".join(body)
        + "\n}\n"
    )
    raw = run_compute(source, [packed], 4 * (1 + len(packed) * words), len(packed))
    got = np.frombuffer(raw, np.uint32)
    return int(got[0]), got[1 : 1 + len(packed) * words].reshape(len(packed), words)


def _expected_words(dtype: np.dtype, packed: np.ndarray) -> np.ndarray:
    cols = []
    for name, _ in _members(dtype):
        field = np.ascontiguousarray(packed[name]).view(np.uint32)
        cols.append(field.reshape(len(packed), -1))
    return np.concatenate(cols, axis=1)


def _distinct(dtype: np.dtype, n: int) -> np.ndarray:
    """Every 4-byte word of every element gets a different value (floats and ints)."""
    raw = np.arange(1, 1 + n * dtype.itemsize // 4, dtype=np.uint32)
    out = np.zeros(n, dtype)
    counter = iter(raw)
    for name in dtype.names:
        base = dtype.fields[name][0].base
        for i in range(n):
            shape = out[name][i].shape
            vals = np.array([next(counter) for _ in range(int(np.prod(shape) or 1))])
            vals = vals + 0.25 if base.kind == "f" else vals
            out[name][i] = vals.reshape(shape) if shape else vals[0]
    return out


STRUCTS = [
    ("Light", packing.LIGHT_DTYPE, "common/lighting.wgsl", 64),
    ("Material", packing.MATERIAL_DTYPE, "common/lighting.wgsl", 64),
    ("Frame", packing.FRAME_DTYPE, "common/camera.wgsl", 176),
]


@pytest.mark.parametrize("struct,dtype,wgsl_file,size", STRUCTS)
def test_struct_layout_matches_wgsl(struct, dtype, wgsl_file, size):
    packed = _distinct(dtype, N_ELEMENTS)
    length, words = _roundtrip(struct, dtype, packed, wgsl_file)
    # arrayLength = buffer bytes / WGSL stride, so this pins the struct size.
    assert dtype.itemsize == size
    assert length == N_ELEMENTS, f"WGSL stride of {struct} != {dtype.itemsize}"
    np.testing.assert_array_equal(words, _expected_words(dtype, packed))


def _scene_lights():
    return (
        AmbientLight(intensity=(0.1, 0.2, 0.3)),
        DirectionalLight(direction=(1.0, 2.0, 2.0), intensity=(0.5, 0.6, 0.7)),
        PointLight(position=(1.0, -2.0, 3.0), attenuation=(1.0, 0.5, 0.25)),
        SpotLight(
            position=(0.0, 4.0, 0.0),
            direction=(0.0, -3.0, 0.0),
            cutoff_deg=60.0,
            exponent=8.0,
        ),
    )


def test_pack_lights_values():
    lights = _scene_lights()
    packed = packing.pack_lights(lights)
    assert packed.dtype == packing.LIGHT_DTYPE and len(packed) == 4
    np.testing.assert_array_equal(packed["kind"], [0, 1, 2, 3])
    np.testing.assert_allclose(packed["position"][1], np.array([1, 2, 2]) / 3.0)
    np.testing.assert_allclose(packed["attenuation"][2], [1.0, 0.5, 0.25])
    np.testing.assert_allclose(packed["direction"][3], [0.0, -1.0, 0.0])
    np.testing.assert_allclose(packed["cos_cutoff"][3], 0.5, rtol=1e-7)
    assert packed["exponent"][3] == 8.0
    # No lights still gives a bindable one-element buffer.
    assert len(packing.pack_lights(())) == 1


def test_pack_materials_values():
    mats = (
        Material(ka=(0.1, 0.2, 0.3), shininess=7.0),
        Material(model="blinn", vertex_colors=True),
    )
    packed = packing.pack_materials(mats)
    np.testing.assert_allclose(packed["ka"][0], [0.1, 0.2, 0.3], rtol=1e-7)
    np.testing.assert_array_equal(packed["model"], [0, 1])
    np.testing.assert_array_equal(packed["vertex_colors"], [0, 1])
    assert packed["shininess"][0] == 7.0
    assert len(packing.pack_materials(())) == 1


def test_frame_matrix_is_column_major_on_the_gpu():
    """WGSL's ``clip_from_world * p`` on the packed Frame equals the float64 product."""
    scene = Scene(camera=Camera(eye=(1.0, 2.0, 5.0), fov_deg=50.0)).with_output(
        width=320, height=200
    )
    frame = packing.pack_frame(scene)
    points = np.array([[0.0, 0.0, 0.0, 1.0], [1.0, -2.0, 0.5, 1.0]], np.float32)
    source = (
        wgsl_source("common/camera.wgsl")
        + """
@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> frame: Frame;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < arrayLength(&points)) {
        out[gid.x] = frame.clip_from_world * points[gid.x];
    }
}
"""
    )
    raw = run_compute(source, [points], points.nbytes, len(points), uniform=frame)
    got = np.frombuffer(raw, np.float32)[: points.size].reshape(points.shape)
    want = points.astype(np.float64) @ camera.clip_from_world(scene.camera, 320, 200).T
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)
    assert frame["n_lights"][0] == 0 and frame["orthographic"][0] == 0
    np.testing.assert_array_equal(frame["viewport"][0], [320.0, 200.0])


@pytest.mark.parametrize("dtype", [packing.VERTEX_DTYPE, packing.FLAT_VERTEX_DTYPE])
def test_vertex_layout_follows_the_dtype(dtype):
    layout = packing.vertex_buffer_layout(dtype, first_location=2)
    assert layout["array_stride"] == dtype.itemsize
    assert dtype.itemsize % 4 == 0  # WebGPU: vertex strides are multiples of 4
    offsets = sorted(dtype.fields[n][1] for n in dtype.names)
    assert [a["offset"] for a in layout["attributes"]] == offsets
    assert [a["shader_location"] for a in layout["attributes"]] == list(
        range(2, 2 + len(offsets))
    )
    # The attributes tile the stride without overlap.
    ends = [dtype.fields[n][1] + dtype.fields[n][0].itemsize for n in dtype.names]
    assert max(ends) == dtype.itemsize


def test_pack_flat_vertices_carries_face_data():
    scene = Scene(
        objects=(
            Object(mesh=MeshSpec("plane", (("size", (2.0, 2.0)), ("subdivisions", 1)))),
        )
    )
    draw = prepare(scene)
    flat = packing.pack_flat_vertices(draw, "centroid")
    assert len(flat) == 3 * draw.n_faces
    centroid = draw.positions[draw.faces[1]].mean(axis=0)
    np.testing.assert_allclose(flat["sample_point"][3:6], np.tile(centroid, (3, 1)))
    np.testing.assert_allclose(flat["position"][3:6], draw.positions[draw.faces[1]])
    first = packing.pack_flat_vertices(draw, "first_vertex")
    np.testing.assert_allclose(
        first["sample_point"][3], draw.positions[draw.faces[1, 0]]
    )
    np.testing.assert_allclose(flat["face_normal"][:, 2], 1.0)
