"""Tests for tests/support/twin.py: the harness running WGSL functions per element."""

import numpy as np
import pytest

from support import twin
from support.twin import WGSL_TYPES, Dispatch, dispatch_plan, run_twin

LIMITS = {
    "max-storage-buffer-binding-size": 128 << 20,
    "max-buffer-size": 1 << 31,
    "max-compute-workgroups-per-dimension": 65535,
}

#: One identity function per supported type: a value must come back bit for bit, which
#: checks the host layout (vec3 padded to 16 bytes) against WGSL's.
CANONICAL_TYPES = [name for name in WGSL_TYPES if name == WGSL_TYPES[name].name]
IDENTITY_WGSL = "\n".join(
    f"fn ident_{k}(x: {name}) -> {name} {{ return x; }}"
    for k, name in enumerate(CANONICAL_TYPES)
)


def sample(t: twin.WgslType, n: int) -> np.ndarray:
    """Distinct values of type t: shape [n] for scalars, [n, components] for vectors."""
    count = n * t.components
    if t.dtype.kind == "f":
        values = np.linspace(-1e3, 1e3, count).astype(np.float32)
    elif t.dtype.kind == "u":
        values = (np.arange(count, dtype=np.uint64) * 2654435761 % 2**32).astype(
            np.uint32
        )
    else:
        values = (np.arange(count, dtype=np.int64) * 2654435761 % 2**32 - 2**31).astype(
            np.int32
        )
    return values.reshape(n) if t.is_scalar else values.reshape(n, t.components)


# --------------------------------------------------------------------------------------
# Host-side planning (no GPU)
# --------------------------------------------------------------------------------------


def check_plan(plan: list[Dispatch], n: int, limits: dict, element_bytes: int) -> None:
    max_groups = limits["max-compute-workgroups-per-dimension"]
    assert sum(d.count for d in plan) == n
    assert [d.start for d in plan] == [
        sum(d.count for d in plan[:k]) for k in range(len(plan))
    ]
    for d in plan:
        assert d.count * element_bytes <= limits["max-storage-buffer-binding-size"]
        assert 1 <= d.groups_x <= max_groups and 1 <= d.groups_y <= max_groups
        # Enough invocations for the chunk, and less than one extra row of waste.
        assert d.groups_x * d.groups_y * twin.WORKGROUP_SIZE >= d.count
        assert (d.groups_x * (d.groups_y - 1)) * twin.WORKGROUP_SIZE < d.count


def test_dispatch_plan_small_run_is_one_1d_dispatch():
    assert dispatch_plan(1000, 16, LIMITS) == [Dispatch(0, 1000, 16, 1)]
    assert dispatch_plan(64, 4, LIMITS) == [Dispatch(0, 64, 1, 1)]
    assert dispatch_plan(0, 4, LIMITS) == []


def test_dispatch_plan_2d_beyond_65535_workgroups():
    n = 2**24  # 262,144 workgroups of 64
    plan = dispatch_plan(n, 4, LIMITS)
    assert len(plan) == 1 and plan[0].groups_y == 5
    check_plan(plan, n, LIMITS, 4)


def test_dispatch_plan_chunks_to_binding_size():
    n = 2**24
    plan = dispatch_plan(n, 16, LIMITS)  # vec4: 256 MiB in all, 128 MiB per binding
    assert len(plan) == 2 and plan[0].count == 2**23
    check_plan(plan, n, LIMITS, 16)
    tiny = dict(
        LIMITS,
        **{
            "max-storage-buffer-binding-size": 1024,
            "max-compute-workgroups-per-dimension": 3,
        },
    )
    plan = dispatch_plan(1000, 16, tiny)  # 64 elements per chunk
    assert len(plan) == 16 and plan[-1] == Dispatch(960, 40, 1, 1)
    check_plan(plan, 1000, tiny, 16)
    few_groups = dict(LIMITS, **{"max-compute-workgroups-per-dimension": 4})
    plan = dispatch_plan(5000, 4, few_groups)  # at most 4 x 4 workgroups a chunk
    assert [d.count for d in plan] == [1024] * 4 + [904]
    check_plan(plan, 5000, few_groups, 4)


def test_dispatch_plan_rejects_impossible_requests():
    with pytest.raises(ValueError, match="does not fit"):
        dispatch_plan(
            10, 4096, dict(LIMITS, **{"max-storage-buffer-binding-size": 4096})
        )
    with pytest.raises(ValueError):
        dispatch_plan(-1, 4, LIMITS)


def test_entry_point_text():
    code = twin.entry_point("mix3", ["vec3<f32>", "f32"], "vec4f")
    assert "var<storage, read> twin_in_0: array<vec3<f32>>;" in code
    assert "var<storage, read> twin_in_1: array<f32>;" in code
    assert "@binding(2) var<storage, read_write> twin_out: array<vec4<f32>>;" in code
    assert "twin_out[i] = mix3(twin_in_0[i], twin_in_1[i]);" in code


def test_type_table():
    assert (
        WGSL_TYPES["vec3<f32>"].stride == 4
        and WGSL_TYPES["vec3<f32>"].element_bytes == 16
    )
    assert WGSL_TYPES["vec2u"] is WGSL_TYPES["vec2<u32>"]
    assert WGSL_TYPES["i32"].is_scalar and not WGSL_TYPES["vec4i"].is_scalar
    assert twin.wgsl_type(" vec3 < f32 > ") is WGSL_TYPES["vec3<f32>"]
    with pytest.raises(ValueError, match="not supported"):
        twin.wgsl_type("mat3x3<f32>")


# --------------------------------------------------------------------------------------
# Compute passes
# --------------------------------------------------------------------------------------


@pytest.mark.gpu
@pytest.mark.parametrize(
    "k, name", list(enumerate(CANONICAL_TYPES)), ids=CANONICAL_TYPES
)
def test_identity_round_trips_every_type(gpu, k, name):
    t = WGSL_TYPES[name]
    x = sample(t, 1000)
    got = run_twin(IDENTITY_WGSL, f"ident_{k}", [x], [name], name, gpu=gpu)
    assert got.dtype == t.dtype and got.shape == x.shape
    np.testing.assert_array_equal(got, x)


@pytest.mark.gpu
def test_broadcasting_several_arguments(gpu):
    src = (
        "fn madd(a: vec3<f32>, b: f32, c: vec3<f32>) -> vec3<f32> { return a * b + c; }"
    )
    rng = np.random.default_rng(0)
    a, b, c = rng.random((4, 1, 3)), rng.random(5), rng.random(3)
    got = run_twin(src, "madd", [a, b, c], ["vec3<f32>", "f32", "vec3<f32>"], gpu=gpu)
    assert got.shape == (4, 5, 3)
    ref = a.astype(np.float32) * b.astype(np.float32)[:, None] + c.astype(np.float32)
    np.testing.assert_allclose(got, ref, rtol=2e-7)


@pytest.mark.gpu
def test_scalar_result_and_mixed_types(gpu):
    src = "fn pick(v: vec4<f32>, k: u32) -> f32 { return v[k]; }"
    v = np.arange(40, dtype=np.float32).reshape(10, 4)
    k = np.arange(10, dtype=np.uint32) % 4
    got = run_twin(src, "pick", [v, k], ["vec4<f32>", "u32"], "f32", gpu=gpu)
    np.testing.assert_array_equal(got, v[np.arange(10), k])


@pytest.mark.gpu
def test_2d_dispatch_covers_every_element(gpu):
    # More than 65,535 workgroups of 64, and not a multiple of 64: every element is
    # computed once, none is skipped or written twice.
    n = 65535 * 64 + 100
    src = "fn affine(i: u32) -> u32 { return 3u * i + 7u; }"
    i = np.arange(n, dtype=np.uint32)
    got = run_twin(src, "affine", [i], ["u32"], "u32", gpu=gpu)
    np.testing.assert_array_equal(got, 3 * i + 7)


@pytest.mark.gpu
def test_chunks_beyond_the_binding_size_limit(gpu):
    # vec4<f32> in and out: 16 bytes each, so a run of 2^23 + 67 elements needs more
    # than one 128 MiB binding. Each element encodes its own index.
    limit = gpu.device.limits["max-storage-buffer-binding-size"]
    n = limit // 16 + 67
    src = "fn shift(v: vec4<u32>) -> vec4<u32> { return v.yzwx + vec4<u32>(1u); }"
    i = np.arange(n, dtype=np.uint32)
    v = np.stack([i, i ^ 0x55555555, ~i, i * 3], axis=-1)
    assert len(dispatch_plan(n, 16, gpu.device.limits)) >= 2
    got = run_twin(src, "shift", [v], ["vec4<u32>"], "vec4<u32>", gpu=gpu)
    np.testing.assert_array_equal(got, np.roll(v, -1, axis=-1) + 1)


@pytest.mark.gpu
def test_pipelines_are_cached(gpu):
    src = "fn twice(x: f32) -> f32 { return 2.0 * x; }"
    run_twin(src, "twice", [np.ones(3)], ["f32"], "f32", gpu=gpu)
    hits = twin._pipeline.cache_info().hits
    got = run_twin(src, "twice", [np.arange(3.0)], ["f32"], "f32", gpu=gpu)
    assert twin._pipeline.cache_info().hits == hits + 1
    np.testing.assert_array_equal(got, [0, 2, 4])


def test_empty_input_needs_no_gpu():
    got = run_twin(
        "fn f(x: vec3<f32>) -> vec4<f32> { return vec4(x, 1.0); }",
        "f",
        [np.zeros((0, 3))],
        out_type="vec4<f32>",
        gpu=None,
    )
    assert got.shape == (0, 4) and got.dtype == np.float32


@pytest.mark.gpu
def test_errors_are_clear(gpu):
    src = "fn f(x: vec3<f32>) -> vec3<f32> { return x; }"
    with pytest.raises(ValueError, match=r"inputs\[0\] has shape \(4, 2\)"):
        run_twin(src, "f", [np.zeros((4, 2))], gpu=gpu)
    with pytest.raises(ValueError, match="2 inputs but 1 in_types"):
        run_twin(src, "f", [np.zeros(3), np.zeros(3)], ["vec3<f32>"], gpu=gpu)
    with pytest.raises(ValueError, match="do not broadcast"):
        run_twin(
            "fn g(a: f32, b: f32) -> f32 { return a + b; }",
            "g",
            [np.zeros(3), np.zeros(4)],
            ["f32", "f32"],
            "f32",
            gpu=gpu,
        )
    with pytest.raises(ValueError, match="not a WGSL identifier"):
        run_twin(src, "f(x); //", [np.zeros(3)], gpu=gpu)
    with pytest.raises(ValueError, match=r"could not build missing\(vec3<f32>\)"):
        run_twin(src, "missing", [np.zeros(3)], gpu=gpu)
