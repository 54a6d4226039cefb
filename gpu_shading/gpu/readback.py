"""Reading GPU buffers and textures back into numpy arrays.

Texture copies go through a buffer whose rows are padded to ``bytes_per_row``, a
multiple of 256 bytes (WebGPU's ``COPY_BYTES_PER_ROW_ALIGNMENT``), whatever the width;
:func:`texture_rows` gives that pitch and :func:`unpad_rows` drops the padding again.
The staging buffers are passed in by the caller, so a renderer that keeps them
allocates nothing per frame.
"""

from __future__ import annotations

import numpy as np
import wgpu

#: WebGPU requires ``bytes_per_row`` of a texture copy to be a multiple of this.
ROW_ALIGNMENT = 256


def texture_rows(width: int, bytes_per_pixel: int) -> int:
    """Bytes per row of a texture copy: ``width * bytes_per_pixel``, rounded up to
    a multiple of 256."""
    unpadded = width * bytes_per_pixel
    return -(-unpadded // ROW_ALIGNMENT) * ROW_ALIGNMENT


def staging_buffer(device, size: int, label: str = "readback") -> wgpu.GPUBuffer:
    """A ``MAP_READ | COPY_DST`` buffer of ``size`` bytes."""
    return device.create_buffer(
        label=label,
        size=size,
        usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST,
    )


def copy_texture(
    encoder,
    texture,
    staging: wgpu.GPUBuffer,
    width: int,
    height: int,
    bytes_per_pixel: int,
    aspect: str = "all",
) -> None:
    """Record a copy of a whole 2-d texture into ``staging`` (rows padded to 256)."""
    encoder.copy_texture_to_buffer(
        {"texture": texture, "mip_level": 0, "origin": (0, 0, 0), "aspect": aspect},
        {
            "buffer": staging,
            "offset": 0,
            "bytes_per_row": texture_rows(width, bytes_per_pixel),
            "rows_per_image": height,
        },
        (width, height, 1),
    )


def map_read(staging: wgpu.GPUBuffer, size: int | None = None) -> memoryview:
    """Map ``staging`` for reading (waits for the GPU), copy out, unmap."""
    staging.map_sync(wgpu.MapMode.READ, 0, size)
    try:
        return staging.read_mapped(0, size, copy=True)
    finally:
        staging.unmap()


def map_array(staging: wgpu.GPUBuffer, size: int, dtype) -> np.ndarray:
    """:func:`map_read` as a flat numpy array of ``dtype``."""
    return np.frombuffer(map_read(staging, size), dtype=dtype)


def unpad_rows(
    data, width: int, height: int, dtype: np.dtype, channels: int
) -> np.ndarray:
    """The padded rows of a texture copy as ``dtype [height, width, channels]``."""
    dtype = np.dtype(dtype)
    pitch = texture_rows(width, channels * dtype.itemsize)
    raw = np.frombuffer(data, dtype=np.uint8, count=pitch * height)
    rows = raw.reshape(height, pitch)[:, : width * channels * dtype.itemsize]
    return np.ascontiguousarray(rows).view(dtype).reshape(height, width, channels)


def read_buffer(device, buffer: wgpu.GPUBuffer, size: int) -> memoryview:
    """Copy ``size`` bytes of a ``COPY_SRC`` buffer into a new staging buffer and read
    them (tests and one-off reads; a renderer keeps its own staging buffers)."""
    staging = staging_buffer(device, size)
    encoder = device.create_command_encoder()
    encoder.copy_buffer_to_buffer(buffer, 0, staging, 0, size)
    device.queue.submit([encoder.finish()])
    try:
        return map_read(staging, size)
    finally:
        staging.destroy()
