"""The colour models' WGSL twins (common/color.wgsl) against the numpy functions, on
the same inputs, through compute passes."""

import numpy as np
import pytest

from gpu_shading import color
from gpu_shading.gpu.shaders import wgsl_source

from support.color_cases import (
    HSV_8BIT_MISMATCHES,
    LAB_8BIT_MAX_ERROR,
    LUT_8BIT_MAX_ERROR,
    SHARMA,
    TWIN_ATOL,
    finite_combos,
    grid,
    hue_diff,
)
from support.twin import run_twin

unit = np.linspace(0.0, 1.0, 33)


unit17 = np.linspace(0.0, 1.0, 17)


degrees = np.arange(0.0, 360.0, 5.0)


ab = np.linspace(-128.0, 128.0, 33)


GRIDS = {
    "rgb": grid(unit, unit, unit),
    "hsv": grid(degrees, unit17, unit17),
    "lab": grid(np.linspace(0, 100, 21), ab, ab),
    "xyz": grid(*[np.linspace(0.0, 1.1, 23)] * 3),
    "xyy": grid(np.linspace(0.05, 0.75, 15), np.linspace(0.05, 0.85, 17), unit[::3]),
    "cmyk": grid(*[np.linspace(0.0, 1.0, 9)] * 4),
    "lch": grid(np.linspace(0, 100, 11), np.linspace(0, 150, 16), degrees),
}


#: (WGSL name, grid, WGSL argument type, WGSL result type, components that are hues)
TWINS = [
    ("linear_to_srgb", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("srgb_to_linear", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_hsv", "rgb", "vec3<f32>", "vec3<f32>", (0,)),
    ("hsv_to_rgb", "hsv", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_cmy", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("cmy_to_rgb", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_cmyk", "rgb", "vec3<f32>", "vec4<f32>", ()),
    ("cmyk_to_rgb", "cmyk", "vec4<f32>", "vec3<f32>", ()),
    ("rgb_to_xyz", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_rgb", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_xyy", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("xyy_to_xyz", "xyy", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_lab", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("lab_to_xyz", "lab", "vec3<f32>", "vec3<f32>", ()),
    ("lab_to_lch", "lab", "vec3<f32>", "vec3<f32>", (2,)),
    ("lch_to_lab", "lch", "vec3<f32>", "vec3<f32>", ()),
]


TWIN_IDS = [t[0] for t in TWINS]


@pytest.fixture(scope="module")
def color_wgsl():
    return wgsl_source("common/color.wgsl")


def assert_twin_close(name, got, ref, hue_components=()):
    """Compare a twin's f32 result with numpy's float64 one under TWIN_ATOL[name]."""
    got = np.asarray(got, dtype=np.float64)
    err = np.abs(got - ref)
    for k in hue_components:
        err[..., k] = hue_diff(got[..., k], ref[..., k])
    atol = np.asarray(TWIN_ATOL[name])  # one value, or one per component
    worst = err.max() if atol.ndim == 0 else err.reshape(-1, atol.size).max(axis=0)
    assert np.all(np.isfinite(got)), f"{name}: non-finite GPU results"
    assert np.all(worst <= atol), f"{name}: max |GPU - numpy| = {worst} > {atol}"


@pytest.mark.gpu
def test_color_wgsl_compiles_on_its_own(gpu, color_wgsl):
    gpu.device.create_shader_module(code=color_wgsl)


@pytest.mark.gpu
def test_wgsl_constants_match_python(gpu, color_wgsl):
    columns = run_twin(color_wgsl, "rgb_to_xyz", [np.eye(3)], gpu=gpu)
    np.testing.assert_allclose(columns.T, color.XYZ_FROM_LINEAR_SRGB, rtol=1e-7)
    inverse = run_twin(color_wgsl, "xyz_to_rgb", [np.eye(3)], gpu=gpu)
    np.testing.assert_allclose(inverse.T, color.LINEAR_SRGB_FROM_XYZ, rtol=1e-7)
    black = run_twin(color_wgsl, "xyz_to_xyy", [np.zeros(3)], gpu=gpu)
    np.testing.assert_allclose(black, [*color.D65_XY, 0], rtol=1e-7)
    white = run_twin(color_wgsl, "xyz_to_lab", [color.D65_WHITE_XYZ], gpu=gpu)
    np.testing.assert_allclose(white, [100, 0, 0], atol=1e-4)


@pytest.mark.gpu
@pytest.mark.parametrize(
    "name, grid_name, in_type, out_type, hues", TWINS, ids=TWIN_IDS
)
def test_twin_matches_numpy_on_dense_grid(
    gpu, color_wgsl, name, grid_name, in_type, out_type, hues
):
    x = GRIDS[grid_name].astype(np.float32)
    got = run_twin(color_wgsl, name, [x], [in_type], out_type, gpu=gpu)
    ref = getattr(color, name)(x.astype(np.float64))
    assert_twin_close(name, got, ref, hues)


@pytest.mark.gpu
@pytest.mark.parametrize(
    "name, grid_name, in_type, out_type, hues", TWINS, ids=TWIN_IDS
)
def test_twin_finite_combinations(
    gpu, color_wgsl, name, grid_name, in_type, out_type, hues
):
    # Every finite input gives a finite result, equal to numpy's also outside the
    # domain (-1 channels), because the guards sit before the operations.
    x = finite_combos(4 if in_type == "vec4<f32>" else 3)
    got = run_twin(color_wgsl, name, [x], [in_type], out_type, gpu=gpu)
    assert_twin_close(name, got, getattr(color, name)(x), hues)


@pytest.mark.gpu
def test_twin_gamma_curves(gpu, color_wgsl):
    x = GRIDS["rgb"].astype(np.float32)
    for name in ("linear_to_gamma", "gamma_to_linear"):
        for g in (1.0, 1.8, 2.2, 2.4):
            got = run_twin(
                color_wgsl, name, [x, np.float32(g)], ["vec3<f32>", "f32"], gpu=gpu
            )
            assert_twin_close(name, got, getattr(color, name)(x.astype(np.float64), g))


@pytest.mark.gpu
def test_twin_cie1931_cmf(gpu, color_wgsl):
    lam = np.linspace(360.0, 830.0, 4701, dtype=np.float32)
    got = run_twin(color_wgsl, "cie1931_cmf", [lam], ["f32"], "vec3<f32>", gpu=gpu)
    assert_twin_close("cie1931_cmf", got, color.cie1931_cmf(lam.astype(np.float64)))
    far = np.array([-1e30, -1.0, 0.0, 1e30], dtype=np.float32)
    assert np.all(
        np.isfinite(run_twin(color_wgsl, "cie1931_cmf", [far], ["f32"], gpu=gpu))
    )


@pytest.mark.gpu
def test_twin_delta_e(gpu, color_wgsl):
    # Random pairs: small differences (the formula's purpose) and arbitrary ones.
    rng = np.random.default_rng(1)
    n = 20000
    base = np.column_stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, (n, 2))])
    near = base + rng.normal(0.0, 5.0, (n, 3))
    far = np.column_stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, (n, 2))])
    lab1 = np.vstack([base, base]).astype(np.float32)
    lab2 = np.vstack([near, far]).astype(np.float32)
    for name in ("delta_e_76", "delta_e_2000"):
        got = run_twin(color_wgsl, name, [lab1, lab2], out_type="f32", gpu=gpu)
        ref = getattr(color, name)(lab1.astype(np.float64), lab2.astype(np.float64))
        assert_twin_close(name, got, ref)
        pairs = finite_combos(3) * 50.0
        got = run_twin(
            color_wgsl, name, [pairs[:, None], pairs[None]], out_type="f32", gpu=gpu
        )
        assert_twin_close(name, got, getattr(color, name)(pairs[:, None], pairs[None]))
    sharma = run_twin(
        color_wgsl,
        "delta_e_2000",
        [SHARMA[:, 0:3], SHARMA[:, 3:6]],
        out_type="f32",
        gpu=gpu,
    )
    np.testing.assert_allclose(
        sharma, SHARMA[:, 6], atol=TWIN_ATOL["delta_e_2000"], rtol=0
    )


@pytest.mark.gpu
def test_twin_quantize(gpu, color_wgsl):
    # Values near but not on the .5 ties (a tie may round either way in f32).
    k = np.arange(255.0)
    c = np.concatenate(
        [
            np.arange(256) / 255.0,
            (k + 0.499) / 255.0,
            (k + 0.501) / 255.0,
            [-1, 2, -0.0],
        ]
    )
    got = run_twin(color_wgsl, "quantize", [c], ["f32"], "u32", gpu=gpu)
    np.testing.assert_array_equal(got, color.quantize(c))


#: Test-only WGSL (valid on its own once composed after color.wgsl): colour index ->
#: packed 8-bit results of four paths, one per component.
EXHAUSTIVE_WGSL = """
fn unpack_rgb8(i: u32) -> vec3<f32> {
    return vec3<f32>(f32(i >> 16u), f32((i >> 8u) & 255u), f32(i & 255u)) / 255.0;
}

fn pack_rgb8(c: vec3<f32>) -> u32 {
    return (quantize(c.r) << 16u) | (quantize(c.g) << 8u) | quantize(c.b);
}

fn all_paths(i: u32) -> vec4<u32> {
    let rgb = unpack_rgb8(i);
    // x: rgb -> hsv -> rgb.
    let hsv = pack_rgb8(hsv_to_rgb(rgb_to_hsv(rgb)));
    // y: 8-bit linear rgb -> xyz -> lab -> xyz -> rgb.
    let lab_linear = pack_rgb8(xyz_to_rgb(lab_to_xyz(xyz_to_lab(rgb_to_xyz(rgb)))));
    // z: the same for 8-bit sRGB-encoded colours, decoded and re-encoded.
    let lab = xyz_to_lab(rgb_to_xyz(srgb_to_linear(rgb)));
    let lab_srgb = pack_rgb8(linear_to_srgb(xyz_to_rgb(lab_to_xyz(lab))));
    // w: 8-bit linear -> sRGB encoding in float -> 8 bits (what the LUT tabulates).
    let lut = pack_rgb8(linear_to_srgb(rgb));
    return vec4<u32>(hsv, lab_linear, lab_srgb, lut);
}
"""


ALL_COLOURS = np.arange(2**24, dtype=np.uint32)


def unpack(packed: np.ndarray) -> np.ndarray:
    """uint32 0xRRGGBB -> int16 [..., 3]."""
    return np.stack([(packed >> s) & 255 for s in (16, 8, 0)], axis=-1).astype(np.int16)


@pytest.fixture(scope="module")
def all_paths(gpu, color_wgsl):
    return run_twin(
        color_wgsl + EXHAUSTIVE_WGSL,
        "all_paths",
        [ALL_COLOURS],
        ["u32"],
        "vec4<u32>",
        gpu=gpu,
    )


@pytest.mark.gpu
def test_hsv_round_trip_all_8bit_colours(all_paths):
    mismatches = int(np.count_nonzero(all_paths[:, 0] != ALL_COLOURS))
    assert mismatches == HSV_8BIT_MISMATCHES, f"{mismatches} of 2^24 colours changed"


@pytest.mark.gpu
@pytest.mark.parametrize("column, path", [(1, "linear"), (2, "sRGB-encoded")])
def test_lab_round_trip_all_8bit_colours(all_paths, column, path):
    err = np.abs(unpack(all_paths[:, column]) - unpack(ALL_COLOURS))
    worst = int(err.max())
    changed = int(np.count_nonzero(err.max(axis=1)))
    print(
        f"Lab round trip ({path}): max 8-bit error {worst}, {changed} colours changed"
    )
    assert worst <= LAB_8BIT_MAX_ERROR


@pytest.mark.gpu
def test_srgb_lut_path_all_8bit_colours(all_paths):
    lut = color.gamma_lut("srgb")
    # apply_lut(code / 255, lut) == lut[k][code] because quantize(code / 255) == code
    # (test_quantize_and_lut), so index the LUT with the codes directly.
    codes = unpack(ALL_COLOURS)
    expect = np.stack([lut[k][codes[:, k]] for k in range(3)], axis=-1).astype(np.int16)
    np.testing.assert_array_equal(
        color.apply_lut(codes[:4096] / 255.0, lut), expect[:4096]
    )
    err = np.abs(unpack(all_paths[:, 3]) - expect)
    worst = int(err.max())
    print(
        f"sRGB LUT path: max 8-bit error {worst}, {int(np.count_nonzero(err))} channels"
    )
    assert worst <= LUT_8BIT_MAX_ERROR


@pytest.mark.gpu
def test_srgb_decode_encode_all_8bit_codes(gpu, color_wgsl):
    # Per channel, so 256 codes are exhaustive; all three lanes see every code.
    codes = np.arange(256)
    rgb = np.stack([codes, codes[::-1], np.roll(codes, 85)], axis=-1) / 255.0
    src = (
        color_wgsl + "fn srgb_round_trip(c: vec3<f32>) -> vec3<f32> {\n"
        "    return linear_to_srgb(srgb_to_linear(c));\n}\n"
    )
    back = run_twin(src, "srgb_round_trip", [rgb], gpu=gpu)
    np.testing.assert_array_equal(color.quantize(back), color.quantize(rgb))
