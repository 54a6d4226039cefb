"""Hard cases stay numerically stable on every backend (see cases.py for the list).

For each case and backend: no crash, no NaN or Inf in the linear output or the
G-buffer, the case's own analytic expectation where it has one, and -- for the GPU
backends -- agreement with the oracle within the usual tolerances.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpu_shading import MeshError, SceneError, color, render, scene_from_dict
from gpu_shading.backends import reference
from gpu_shading.frame import ScreenTriangles
from gpu_shading.mesh import prepare
from gpu_shading.scene import Output, Scene

from support.hard_cases import CASES, QUAD, QUAD_IDX, make, obj, pixel_camera, tri_mesh

BACKENDS = ["reference", "pipeline", "compute"]


def backend_param(name):
    mod = {
        "pipeline": "gpu_shading.backends.pipeline",
        "compute": "gpu_shading.backends.compute",
    }.get(name)
    missing = mod is not None and importlib.util.find_spec(mod) is None
    return pytest.param(
        name,
        marks=pytest.mark.skipif(
            missing, reason=f"backend {name!r} is not in this checkout"
        ),
    )


ALL_BACKENDS = [backend_param(b) for b in BACKENDS]


def assert_finite(r):
    assert np.isfinite(r.linear).all(), "NaN/Inf in the linear image"
    assert r.linear.min() >= 0.0 and r.linear.max() <= 1.0
    gb = r.gbuffer
    if gb is None:
        return
    cov = gb.coverage
    if gb.depth is not None:
        assert np.isfinite(gb.depth[cov]).all(), "NaN/Inf depth on covered pixels"
        assert not np.isnan(gb.depth).any()
    if gb.bary is not None:
        assert np.isfinite(gb.bary).all(), "NaN/Inf barycentrics"


@pytest.mark.parametrize("backend", ALL_BACKENDS)
@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_case(case, backend):
    scene = case.build()
    r = render(scene, backend=backend)
    assert_finite(r)
    if case.check is not None:
        case.check(r)
    if backend != "reference":
        oracle = reference.render(scene)
        # Framebuffer levels (before the gamma LUT, which stretches one dark level into
        # up to 13 sRGB levels): the quantity both backends round.
        diff = np.abs(
            color.quantize(r.linear).astype(int)
            - color.quantize(oracle.linear).astype(int)
        )
        both = (
            r.gbuffer.coverage & oracle.gbuffer.coverage
            if r.gbuffer is not None
            else np.ones(diff.shape[:2], bool)
        )
        if both.any() and case.name != "z_fighting_coplanar":
            assert diff[both].max() <= 3, f"{case.name}: max 8-bit diff {diff.max()}"


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_z_fighting_is_deterministic(backend):
    scene = next(c for c in CASES if c.name == "z_fighting_coplanar").build()
    first = render(scene, backend=backend).image
    for _ in range(5):
        assert (render(scene, backend=backend).image == first).all()


def test_z_fighting_oracle_resolves_ties_by_lower_index():
    scene = next(c for c in CASES if c.name == "z_fighting_coplanar").build()
    r = reference.render(scene)
    ids = r.gbuffer.triangle_id[r.gbuffer.coverage]
    # The overlap region belongs to the quad (triangles 0 and 1), drawn first.
    assert set(np.unique(ids)) <= {0, 1, 2}
    overlap_px = (r.linear[..., 2] > 0.99) & (r.linear[..., 0] > 0.99)
    assert overlap_px.sum() > 100  # white quad pixels, including the overlap


def test_non_unit_normals_render_like_unit_normals():
    a = next(c for c in CASES if c.name == "non_unit_input_normals").build()
    b = make([obj(tri_mesh(QUAD, QUAD_IDX, normals=[[0, 0, 1]] * 4), normals="file")])
    np.testing.assert_allclose(
        reference.render(a).linear, reference.render(b).linear, atol=1e-12
    )


def test_normals_opposite_to_winding_give_ambient_only():
    r = reference.render(
        next(c for c in CASES if c.name == "normals_opposite_to_winding").build()
    )
    cov = r.gbuffer.coverage
    np.testing.assert_allclose(r.linear[cov], 0.2 * 0.1, atol=1e-12)


# ----------------------------------------------------------------- input errors


@pytest.mark.parametrize("backend", ALL_BACKENDS)
@pytest.mark.parametrize(
    "bad, match",
    [
        (
            {"positions": [[0, 0, 0], [1, 0, 0], [0, float("nan"), 0]]},
            r"positions\[2\]",
        ),
        (
            {"positions": [[0, 0, 0], [float("inf"), 0, 0], [0, 1, 0]]},
            r"positions\[1\]",
        ),
        ({"normals": [[0, 0, 1], [0, 0, 1], [float("nan"), 0, 1]]}, r"normals\[2\]"),
        ({"indices": [[0, 1, 2], [0, 1, 5]]}, r"faces\[1\] = \[0, 1, 5\]"),
    ],
)
def test_bad_mesh_data_names_the_first_bad_index(backend, bad, match):
    mesh = {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "indices": [[0, 1, 2]]}
    mesh.update(bad)
    scene = make(
        [
            obj(
                tri_mesh(
                    mesh["positions"],
                    mesh["indices"],
                    **({"normals": mesh["normals"]} if "normals" in mesh else {}),
                ),
                normals="file",
            )
        ]
    )
    with pytest.raises(MeshError, match=match):
        render(scene, backend=backend)


@pytest.mark.parametrize(
    "backend", [b for b in ALL_BACKENDS if b.values[0] != "reference"]
)
def test_resolution_above_the_device_limit_is_refused(backend):
    scene = Scene(
        objects=(obj(tri_mesh(QUAD, QUAD_IDX)),), output=Output(width=40000, height=8)
    )
    # Beyond the largest size any scene may ask for (16384, above lavapipe's own
    # limit): refused by the validation every scene gets, naming the field.
    with pytest.raises(SceneError, match=r"output\.width = 40000: must be in"):
        render(scene, backend=backend)


@pytest.mark.parametrize(
    "backend", [b for b in ALL_BACKENDS if b.values[0] != "reference"]
)
def test_mesh_larger_than_the_binding_limit(gpu, backend):
    """A mesh whose buffers exceed the device's max-storage-buffer-binding-size. The
    real case (5.2M triangles against lavapipe's 128 MiB) takes a minute, so the
    limit is lowered to 32 KiB (Gpu.with_limits, a test hook): 5,120 triangles need
    64 bytes each as screen triangles. The compute backend splits them into chunks;
    the pipeline backend keeps its mesh in vertex and index buffers, which that limit
    does not bound. Either way the render agrees with the oracle."""
    from gpu_shading.mesh import prepare
    from gpu_shading.scene import MeshSpec

    limit = 32 << 10
    small_gpu = gpu.with_limits({"max-storage-buffer-binding-size": limit})
    sphere = MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 4)))
    scene = make([obj(sphere)], mode="gouraud")
    draw = prepare(scene)
    assert 64 * draw.n_faces > 8 * limit
    if backend == "compute":
        from gpu_shading.testing import ComputeProbe

        r = ComputeProbe(scene, draw, gpu=small_gpu)
        assert len(r.stage.chunks) >= 8
        out = r.render()
    else:
        from gpu_shading import Renderer

        out = Renderer(backend, gpu=small_gpu).render(scene, outputs=("gbuffer",))
    assert_finite(out)
    oracle = reference.render(scene, draw)
    cov, ref_cov = out.gbuffer.coverage, oracle.gbuffer.coverage
    assert ref_cov.sum() > 500
    # Coverage differs only where float32 and float64 snap an edge differently.
    assert (cov != ref_cov).sum() <= 0.02 * ref_cov.sum()
    both = cov & ref_cov
    diff = np.abs(
        color.quantize(out.linear).astype(int)
        - color.quantize(oracle.linear).astype(int)
    )
    assert diff[both].max() <= 3


# ----------------------------------------------------------------- properties

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
vec = st.tuples(finite, finite, finite)


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    tris=st.lists(st.tuples(vec, vec, vec), min_size=1, max_size=6),
    shininess=st.sampled_from([0.0, 1e-3, 1.0, 50.0, 1e4, 1e6]),
    mode=st.sampled_from(["flat", "gouraud", "phong"]),
    interp=st.sampled_from(["perspective", "screen"]),
    light_pos=vec,
    att=st.tuples(st.floats(0, 2), st.floats(0, 2), st.floats(0, 2)),
)
def test_random_triangles_and_parameters_never_give_nan(
    tris, shininess, mode, interp, light_pos, att
):
    from gpu_shading.scene import AmbientLight, PointLight, SpotLight

    pos = [p for t in tris for p in t]
    idx = [[3 * i, 3 * i + 1, 3 * i + 2] for i in range(len(tris))]
    scene = make(
        [obj(tri_mesh(pos, idx), shininess=shininess)],
        lights=(
            AmbientLight((0.1,) * 3),
            PointLight(light_pos, (1.0,) * 3, att),
            SpotLight(light_pos, (0.0, 0.0, -1.0), 30.0, 2.0, (1.0,) * 3, att),
        ),
        mode=mode,
        interpolation=interp,
        width=24,
        height=20,
    )
    assert_finite(reference.render(scene))


@settings(deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 7))
def test_random_triangulated_regions_are_covered_exactly_once(seed, n):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1)), -1).reshape(-1, 2)
    pts = (g * (40.0 / n) + 4.0).astype(np.float64)
    inner = (g > 0).all(1) & (g < n).all(1)
    # Jitter below 0.15 cell keeps every quad convex, so the triangulation never folds.
    pts[inner] += rng.uniform(-0.15, 0.15, (inner.sum(), 2)) * (40.0 / n)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v00 = (i * (n + 1) + j).ravel()
    q = np.stack([v00, v00 + 1, v00 + n + 2, v00 + n + 1], 1)
    flip = rng.random(len(q)) < 0.5
    faces = np.concatenate(
        [
            np.where(flip[:, None], q[:, [0, 1, 2]], q[:, [0, 1, 3]]),
            np.where(flip[:, None], q[:, [0, 2, 3]], q[:, [1, 2, 3]]),
        ]
    )
    pos = np.concatenate([pts, np.zeros((len(pts), 1))], 1)
    # One object per triangle, so the depth test cannot hide a double hit: count
    # coverage of every triangle rasterized alone.
    scene = make(
        [obj(tri_mesh(pos, faces))], camera=pixel_camera(48, 48), width=48, height=48
    )
    draw = prepare(scene)
    tris = reference.setup(draw, scene)
    count = np.zeros((48, 48), int)
    for t in range(len(tris.X)):
        sl = slice(t, t + 1)
        one = ScreenTriangles(
            tris.X[sl], tris.Y[sl], tris.z[sl], tris.w[sl], tris.face[sl], tris.bary[sl]
        )
        count += reference.rasterize(one, 48, 48)[0] >= 0
    assert count.max() == 1
    # Pixel centres strictly inside the outline square (4, 44) are all covered.
    assert (count[5:43, 5:43] == 1).all()


KEYS = {
    "camera": ["eye", "target", "up", "fov_deg", "near", "far", "projection", "height"],
    "output": ["size", "gamma", "background"],
    "shading": ["mode", "flat_sample", "interpolation", "cull_backfaces"],
}
junk = st.one_of(
    st.text(max_size=5),
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.lists(st.integers(-5, 5), max_size=4),
    st.floats(allow_nan=False, allow_infinity=False),
)


@settings(deadline=None)
@given(section=st.sampled_from(sorted(KEYS)), data=st.data())
def test_malformed_scene_values_name_the_field(section, data):
    key = data.draw(st.sampled_from(KEYS[section]))
    value = data.draw(junk)
    doc = {section: {key: value}}
    try:
        scene_from_dict(doc, source="fuzz.toml")
    except SceneError as e:
        msg = str(e)
        assert msg.startswith("fuzz.toml: ")
        assert f"{section}." in msg, msg
    # Accepted values must be genuinely valid: the scene then renders.
    else:
        s = scene_from_dict(doc, source="fuzz.toml")
        if s.output.width * s.output.height <= 4096:
            reference.render(s)


@settings(deadline=None)
@given(
    kind=st.sampled_from(["ambient", "directional", "point", "spot"]),
    key=st.sampled_from(
        [
            "intensity",
            "direction",
            "position",
            "cutoff_deg",
            "exponent",
            "attenuation",
            "colour",
        ]
    ),
    value=junk,
)
def test_malformed_lights_name_the_index_and_key(kind, key, value):
    doc = {"lights": [{"type": "ambient"}, {"type": kind, key: value}]}
    try:
        scene_from_dict(doc, source="fuzz.toml")
    except SceneError as e:
        assert "lights[1]" in str(e)
