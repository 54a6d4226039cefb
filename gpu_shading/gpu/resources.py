"""Buffers, textures and bind groups of one renderer, made through one helper that
both GPU backends use. It pads storage sizes as WGSL needs, grows named buffers only
when they must, and counts what it creates (a kept renderer that renders the same
scene again creates nothing: :mod:`gpu_shading.testing` reads the counts)."""

from __future__ import annotations

import numpy as np
import wgpu

U = wgpu.BufferUsage
#: Storage buffers a pass reads and writes, cleared and copied by the encoder.
STORAGE = U.STORAGE | U.COPY_DST | U.COPY_SRC
#: Staging buffers the CPU maps for reading.
MAP_READ = U.MAP_READ | U.COPY_DST

_BINDING_TYPE = {
    "uniform": wgpu.BufferBindingType.uniform,
    "read": wgpu.BufferBindingType.read_only_storage,
    "rw": wgpu.BufferBindingType.storage,
}
#: Sampled-texture bindings read with textureLoad (compute only): texture_2d<u32>,
#: texture_2d<i32>, texture_2d<f32> of an unfilterable format (rgba32float ...).
_TEXTURE_TYPE = {
    "tex_u32": wgpu.TextureSampleType.uint,
    "tex_i32": wgpu.TextureSampleType.sint,
    "tex_f32": wgpu.TextureSampleType.unfilterable_float,
}


def padded(size: int) -> int:
    """Bindings must be non-empty and a multiple of 4 bytes: 16-byte steps, >= 16."""
    return max(16, -(-int(size) // 16) * 16)


def byte_view(data) -> np.ndarray:
    """``data``'s bytes as a flat uint8 array, a view where it is contiguous: what a
    queue write takes without the copy ``tobytes`` makes (a 4.4M-triangle mesh's
    vertices are 122 MB)."""
    a = np.ascontiguousarray(data)
    return a.reshape(-1).view(np.uint8)


class Resources:
    """Creates (and counts) a renderer's GPU objects on ``device``."""

    def __init__(self, device):
        self.device = device
        self.created = {"buffers": 0, "bind_groups": 0, "textures": 0}
        self._named: dict[str, wgpu.GPUBuffer] = {}

    def buffer(self, size: int, usage, label: str = "") -> wgpu.GPUBuffer:
        """A new buffer of at least ``size`` bytes (padded)."""
        self.created["buffers"] += 1
        return self.device.create_buffer(label=label, size=padded(size), usage=usage)

    def buffer_with(self, data: np.ndarray, usage, label: str = "") -> wgpu.GPUBuffer:
        """A new buffer holding ``data``."""
        raw = byte_view(data)
        buf = self.buffer(raw.nbytes, usage | U.COPY_DST, label)
        if raw.nbytes:
            self.device.queue.write_buffer(buf, 0, raw)
        return buf

    def named(self, name: str, size: int, usage) -> wgpu.GPUBuffer:
        """The buffer kept under ``name``, re-created only when ``size`` exceeds it."""
        buf = self._named.get(name)
        if buf is None or buf.size < padded(size) or buf.usage != usage:
            if buf is not None:
                buf.destroy()
            buf = self._named[name] = self.buffer(size, usage, name)
        return buf

    def upload(self, name: str, data: np.ndarray, usage) -> wgpu.GPUBuffer:
        """:meth:`named` holding ``data`` (written every call)."""
        raw = byte_view(data)
        buf = self.named(name, raw.nbytes, usage | U.COPY_DST)
        if raw.nbytes:
            self.device.queue.write_buffer(buf, 0, raw)
        return buf

    def texture(self, label: str, size: tuple[int, int], fmt: str, usage):
        self.created["textures"] += 1
        return self.device.create_texture(
            label=label, size=(size[0], size[1], 1), format=fmt, usage=usage
        )

    def bind_group(self, layout, buffers: dict) -> wgpu.GPUBindGroup:
        """A bind group of whole buffers and textures, {binding: resource}: a buffer,
        a texture view, or an object holding one as ``view`` (a compute backend's
        :class:`~gpu_shading.backends.compute.texels.TexelTable`)."""
        self.created["bind_groups"] += 1

        def resource(r):
            if isinstance(r, wgpu.GPUBuffer):
                return {"buffer": r, "offset": 0, "size": r.size}
            return getattr(r, "view", r)

        return self.device.create_bind_group(
            layout=layout,
            entries=[
                {"binding": b, "resource": resource(r)}
                for b, r in sorted(buffers.items())
            ],
        )


def compute_layout(device, kinds: dict[int, str]):
    """A bind group layout from {binding: 'uniform' | 'read' | 'rw' | 'tex_u32' |
    'tex_i32' | 'tex_f32'} (compute only; the last three: 2-d textures read with
    textureLoad)."""

    def entry(b: int, k: str) -> dict:
        e = {"binding": b, "visibility": wgpu.ShaderStage.COMPUTE}
        if k in _TEXTURE_TYPE:
            e["texture"] = {"sample_type": _TEXTURE_TYPE[k], "view_dimension": "2d"}
        else:
            e["buffer"] = {"type": _BINDING_TYPE[k]}
        return e

    return device.create_bind_group_layout(
        entries=[entry(b, k) for b, k in sorted(kinds.items())]
    )
