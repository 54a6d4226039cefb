"""Test support: run a WGSL compute entry point over storage buffers and read the
results back (the packing round-trips and the lighting twins use it)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import wgpu

from gpu_shading.gpu.device import get_gpu
from gpu_shading.gpu.readback import read_buffer


def run_compute(
    source: str,
    inputs: list[np.ndarray],
    out_bytes: int,
    invocations: int,
    entry: str = "main",
    uniform: np.ndarray | None = None,
    workgroup_size: int = 64,
) -> memoryview:
    """Compile ``source`` and dispatch ``ceil(invocations / workgroup_size)``
    workgroups.

    Bindings (group 0): ``inputs[k]`` at ``@binding(k)`` as read-only storage, the
    output (``out_bytes``, zero-filled) at ``@binding(len(inputs))`` as read-write
    storage, then ``uniform`` (when given) at ``@binding(len(inputs) + 1)``.
    Returns the output buffer's bytes.
    """
    device = get_gpu().device
    module = device.create_shader_module(code=source)
    usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
    buffers = []
    for arr in inputs:
        data = np.ascontiguousarray(arr).tobytes()
        buf = device.create_buffer(size=max(16, len(data)), usage=usage)
        device.queue.write_buffer(buf, 0, data)
        buffers.append(buf)
    out = device.create_buffer(
        size=max(16, out_bytes), usage=usage | wgpu.BufferUsage.COPY_SRC
    )
    buffers.append(out)
    if uniform is not None:
        data = np.ascontiguousarray(uniform).tobytes()
        ubuf = device.create_buffer(
            size=len(data), usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        )
        device.queue.write_buffer(ubuf, 0, data)
        buffers.append(ubuf)
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": module, "entry_point": entry}
    )
    bind_group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": k, "resource": {"buffer": b, "offset": 0, "size": b.size}}
            for k, b in enumerate(buffers)
        ],
    )
    encoder = device.create_command_encoder()
    cpass = encoder.begin_compute_pass()
    cpass.set_pipeline(pipeline)
    cpass.set_bind_group(0, bind_group)
    cpass.dispatch_workgroups(max(1, -(-invocations // workgroup_size)))
    cpass.end()
    device.queue.submit([encoder.finish()])
    try:
        return read_buffer(device, out, max(16, out_bytes))
    finally:
        for b in buffers:
            b.destroy()


def _probe_adapter() -> bool:
    """Whether a wgpu adapter can be created, probed in a subprocess so that a broken
    driver cannot take the test session down with it."""
    code = "from gpu_shading.gpu.device import get_gpu; get_gpu()"
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, timeout=120
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return proc.returncode == 0


HAVE_ADAPTER = _probe_adapter()

#: Mark for test modules that need a wgpu adapter (lavapipe in CI).
requires_gpu = pytest.mark.skipif(
    not HAVE_ADAPTER, reason="no wgpu adapter (install mesa-vulkan-drivers)"
)
