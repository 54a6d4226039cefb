"""Run a WGSL function elementwise on numpy arrays in a compute pass.

This is the harness behind the "twin" tests: every colour and lighting formula exists
once in numpy and once in WGSL under the same name, and ``run_twin`` evaluates the WGSL
one on the same inputs as the numpy one so that the two can be compared.

    out = run_twin(wgsl_source("common/color.wgsl"), "rgb_to_hsv", [rgb])  # [..., 3]

The given module text (any valid WGSL without an entry point of its own named
``twin_main``) is composed with a generated entry point: one read-only storage buffer
per argument, one read-write storage buffer for the result, one invocation per element.
Inputs broadcast against each other over their leading (batch) axes like numpy
arguments do. Large inputs are split into chunks that respect the device's
``max-storage-buffer-binding-size`` and ``max-buffer-size``, and each chunk is
dispatched as a 2D grid of workgroups because one dispatch dimension is limited to
``max-compute-workgroups-per-dimension`` (65,535) workgroups.

Supported argument and result types: ``f32``, ``u32``, ``i32`` and ``vec2``/``vec3``/
``vec4`` of them (also spelled ``vec3f``, ``vec3u``, ``vec3i``). ``vec3`` elements have
a 16-byte stride in a WGSL storage array; the host pads them to four components.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import wgpu

from gpu_shading.gpu.device import Gpu, get_gpu

#: Invocations per workgroup of the generated entry point.
WORKGROUP_SIZE = 64


@dataclass(frozen=True)
class WgslType:
    """How one WGSL scalar or vector type is laid out in a storage array."""

    name: str  # canonical spelling, e.g. "vec3<f32>"
    dtype: np.dtype  # numpy dtype of one component
    components: int  # 1 for scalars
    stride: int  # components per array element on the host (vec3 -> 4)

    @property
    def is_scalar(self) -> bool:
        return self.name in ("f32", "u32", "i32")

    @property
    def element_bytes(self) -> int:
        return self.stride * 4


def _build_types() -> Mapping[str, WgslType]:
    types = {}
    for scalar, dtype in (("f32", np.float32), ("u32", np.uint32), ("i32", np.int32)):
        types[scalar] = WgslType(scalar, np.dtype(dtype), 1, 1)
        for n in (2, 3, 4):
            name = f"vec{n}<{scalar}>"
            types[name] = WgslType(name, np.dtype(dtype), n, 4 if n == 3 else n)
            types[f"vec{n}{scalar[0]}"] = types[name]  # vec3f, vec3u, vec3i
    return MappingProxyType(types)


#: The WGSL types ``run_twin`` can pass in and out, by spelling.
WGSL_TYPES: Mapping[str, WgslType] = _build_types()

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def wgsl_type(name: str) -> WgslType:
    """Look up a supported WGSL type by name (whitespace ignored)."""
    key = "".join(str(name).split())
    if key not in WGSL_TYPES:
        supported = ", ".join(t for t in WGSL_TYPES if "<" in t or len(t) == 3)
        raise ValueError(f"WGSL type {name!r} is not supported; use one of {supported}")
    return WGSL_TYPES[key]


def entry_point(fn_name: str, in_types: Sequence[str], out_type: str) -> str:
    """The generated compute entry point ``twin_main`` that calls ``fn_name`` once per
    element: bindings 0..n-1 are the arguments, binding n the result."""
    ins = [wgsl_type(t) for t in in_types]
    out = wgsl_type(out_type)
    lines = [
        f"@group(0) @binding({k}) var<storage, read> twin_in_{k}: array<{t.name}>;"
        for k, t in enumerate(ins)
    ]
    lines.append(
        f"@group(0) @binding({len(ins)}) "
        f"var<storage, read_write> twin_out: array<{out.name}>;"
    )
    args = ", ".join(f"twin_in_{k}[i]" for k in range(len(ins)))
    lines += [
        "",
        f"@compute @workgroup_size({WORKGROUP_SIZE})",
        "fn twin_main(@builtin(global_invocation_id) gid: vec3<u32>,",
        "             @builtin(num_workgroups) groups: vec3<u32>) {",
        "    // A 2D grid of workgroups, read row by row, covers > 65,535 workgroups.",
        f"    let i = gid.x + gid.y * groups.x * {WORKGROUP_SIZE}u;",
        "    if (i >= arrayLength(&twin_out)) {",
        "        return;",
        "    }",
        f"    twin_out[i] = {fn_name}({args});",
        "}",
    ]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Dispatch:
    """One chunk of a run: elements ``[start, start + count)``, dispatched as
    ``(groups_x, groups_y, 1)`` workgroups."""

    start: int
    count: int
    groups_x: int
    groups_y: int


def dispatch_plan(
    n: int, element_bytes: int, limits: dict, workgroup_size: int = WORKGROUP_SIZE
) -> list[Dispatch]:
    """Split ``n`` elements into chunks whose largest buffer (``element_bytes`` per
    element) fits the device limits, each as a 2D grid of workgroups.

    ``limits`` needs ``max-storage-buffer-binding-size``, ``max-buffer-size`` and
    ``max-compute-workgroups-per-dimension``.
    """
    if n < 0 or element_bytes <= 0:
        raise ValueError(f"dispatch_plan: n = {n}, element_bytes = {element_bytes}")
    max_bytes = min(
        limits["max-storage-buffer-binding-size"], limits["max-buffer-size"]
    )
    max_groups = limits["max-compute-workgroups-per-dimension"]
    per_chunk = min(
        max_bytes // element_bytes, max_groups * max_groups * workgroup_size
    )
    per_chunk -= per_chunk % workgroup_size
    if per_chunk <= 0:
        raise ValueError(
            f"dispatch_plan: one workgroup of {element_bytes}-byte elements does not "
            f"fit a {max_bytes}-byte buffer"
        )
    plan = []
    for start in range(0, n, per_chunk):
        count = min(per_chunk, n - start)
        groups = math.ceil(count / workgroup_size)
        groups_y = math.ceil(groups / max_groups)
        groups_x = math.ceil(groups / groups_y)
        plan.append(Dispatch(start, count, groups_x, groups_y))
    return plan


@functools.lru_cache(maxsize=64)
def _pipeline(
    device: wgpu.GPUDevice,
    source: str,
    fn_name: str,
    in_types: tuple[str, ...],
    out_type: str,
) -> wgpu.GPUComputePipeline:
    code = source + "\n" + entry_point(fn_name, in_types, out_type)
    try:
        module = device.create_shader_module(code=code)
        return device.create_compute_pipeline(
            layout="auto", compute={"module": module, "entry_point": "twin_main"}
        )
    except wgpu.GPUError as exc:
        signature = f"{fn_name}({', '.join(in_types)}) -> {out_type}"
        raise ValueError(f"run_twin: could not build {signature}:\n{exc}") from None


def _pack(a: np.ndarray, t: WgslType, batch: tuple[int, ...]) -> np.ndarray:
    """Broadcast one argument to the batch shape and lay it out as ``[n, stride]``."""
    shape = batch if t.is_scalar else batch + (t.components,)
    with np.errstate(over="ignore", invalid="ignore"):  # f64 beyond f32 -> +-inf
        flat = np.broadcast_to(a, shape).reshape(-1, t.components).astype(t.dtype)
    if t.stride == t.components:
        return np.ascontiguousarray(flat)
    padded = np.zeros((flat.shape[0], t.stride), dtype=t.dtype)
    padded[:, : t.components] = flat
    return padded


def run_twin(
    source: str,
    fn_name: str,
    inputs: Sequence[np.ndarray],
    in_types: Sequence[str] | None = None,
    out_type: str = "vec3<f32>",
    *,
    gpu: Gpu | None = None,
) -> np.ndarray:
    """Evaluate the WGSL function ``fn_name`` of ``source`` elementwise.

    ``inputs``: one array per argument. A vector argument has its components on the
    last axis (``vec3<f32>``: ``[..., 3]``); a scalar argument is ``[...]``. The
    leading axes broadcast against each other to the batch shape ``B``.
    ``in_types``: WGSL types of the arguments (default ``vec3<f32>`` for each).
    ``out_type``: WGSL type of the result.

    Returns the result as ``B + (components,)`` for a vector type and ``B`` for a
    scalar, with dtype float32, uint32 or int32. Arguments are converted to the
    component type first (float64 -> float32 rounds; out-of-range integers wrap).
    ``gpu`` defaults to ``get_gpu()``. Raises ValueError for shape or type mismatches
    and for WGSL that does not compile (with the compiler's message).
    """
    if not _IDENTIFIER.match(fn_name):
        raise ValueError(f"run_twin: fn_name = {fn_name!r} is not a WGSL identifier")
    if in_types is None:
        in_types = ("vec3<f32>",) * len(inputs)
    if len(in_types) != len(inputs):
        raise ValueError(
            f"run_twin({fn_name!r}): {len(inputs)} inputs but {len(in_types)} in_types"
        )
    ins = [wgsl_type(t) for t in in_types]
    out = wgsl_type(out_type)

    arrays = [np.asarray(a) for a in inputs]
    batches = []
    for k, (a, t) in enumerate(zip(arrays, ins, strict=True)):
        if t.is_scalar:
            batches.append(a.shape)
            continue
        if a.ndim == 0 or a.shape[-1] != t.components:
            raise ValueError(
                f"run_twin({fn_name!r}): inputs[{k}] has shape {a.shape}, but "
                f"{t.name} needs a last axis of length {t.components}"
            )
        batches.append(a.shape[:-1])
    try:
        batch = np.broadcast_shapes(*batches)
    except ValueError:
        raise ValueError(
            f"run_twin({fn_name!r}): input batch shapes {batches} do not broadcast"
        ) from None
    n = math.prod(batch)
    result_shape = batch if out.is_scalar else batch + (out.components,)
    if n == 0:
        return np.zeros(result_shape, dtype=out.dtype)

    gpu = gpu or get_gpu()
    device = gpu.device
    pipeline = _pipeline(device, source, fn_name, tuple(t.name for t in ins), out.name)
    layout = pipeline.get_bind_group_layout(0)
    packed = [_pack(a, t, batch) for a, t in zip(arrays, ins, strict=True)]
    element_bytes = max([out.element_bytes] + [t.element_bytes for t in ins])
    result = np.empty((n, out.components), dtype=out.dtype)

    for chunk in dispatch_plan(n, element_bytes, device.limits):
        stop = chunk.start + chunk.count
        buffers = [
            device.create_buffer_with_data(
                data=p[chunk.start : stop], usage=wgpu.BufferUsage.STORAGE
            )
            for p in packed
        ]
        out_buffer = device.create_buffer(
            size=chunk.count * out.element_bytes,
            usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC,
        )
        bind_group = device.create_bind_group(
            layout=layout,
            entries=[
                {"binding": k, "resource": {"buffer": b}}
                for k, b in enumerate(buffers + [out_buffer])
            ],
        )
        encoder = device.create_command_encoder()
        compute_pass = encoder.begin_compute_pass()
        compute_pass.set_pipeline(pipeline)
        compute_pass.set_bind_group(0, bind_group)
        compute_pass.dispatch_workgroups(chunk.groups_x, chunk.groups_y, 1)
        compute_pass.end()
        device.queue.submit([encoder.finish()])
        raw = np.frombuffer(device.queue.read_buffer(out_buffer), dtype=out.dtype)
        result[chunk.start : stop] = raw.reshape(chunk.count, out.stride)[
            :, : out.components
        ]
        for b in buffers + [out_buffer]:
            b.destroy()
    return result.reshape(result_shape)
