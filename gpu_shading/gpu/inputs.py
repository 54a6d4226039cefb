"""What both GPU backends' shaders read besides the mesh, in one place.

The two backends differ in how triangles become pixels (a render pipeline, or compute
passes); everything around that is the same and lives here:

* :class:`FrameInputs` -- a scene's shading inputs packed once, in float64 before the
  cast, as :mod:`.packing` lays them out: the camera-relative origin (the eye) and the
  camera matrix for positions relative to it, the frame uniform, the lights (grouped by
  kind, :func:`~gpu_shading.features.shader_lights`), the materials, the gamma LUT and
  the background, with its 8-bit pixel as the oracle quantises it.
* :class:`ShadingInputs` -- the buffers that hold them on one device: uniform buffers
  cached by content (a viewer's every frame has the same materials and LUT), fixed
  buffers written only when their bytes change (the frame uniform and lights follow
  the camera), and placeholders bound where a specialised shader reads nothing.
* :class:`PassTimer` -- timestamp queries around named passes, summed by name.
* :func:`check_output` -- an output size against the device's limits, refused with a
  :class:`~gpu_shading.errors.SceneError` naming ``output.size``.
* :func:`gbuffer` -- the G-buffer from what a backend read back.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import wgpu

from .. import color
from ..errors import SceneError
from ..features import FeatureKey, shader_lights
from ..frame import GBuffer
from ..scene import Material, Scene
from . import packing
from .readback import map_array
from .resources import MAP_READ, STORAGE, Resources, U


@dataclass(frozen=True, eq=False)
class FrameInputs:
    """One scene's shading inputs, packed.

    origin: float64 [3], the eye: positions go to the GPU as ``world - origin``, so
    float32 stays precise near the viewer however far from the world origin the scene
    lies; clip_from_gpu: float64 [4, 4] (:func:`.packing.clip_from_gpu`); frame:
    ``FRAME_DTYPE [1]``; lights: ``LIGHT_DTYPE [max(1, n_lights)]`` in the order both
    shaders sum them; materials: ``MATERIAL_DTYPE [max(1, n)]``; gamma_lut: uint8
    [3, 256] (:func:`gpu_shading.color.gamma_lut`); needs_lut: whether the shaders
    apply it (False for gamma ``none``: quantising is all there is); background:
    float64 [3] clipped to [0, 1]; background8: uint8 [3], its 8-bit pixel.
    """

    origin: np.ndarray
    clip_from_gpu: np.ndarray
    frame: np.ndarray
    lights: np.ndarray
    n_lights: int
    materials: np.ndarray
    gamma_lut: np.ndarray
    needs_lut: bool
    background: np.ndarray
    background8: np.ndarray

    @classmethod
    def pack(
        cls, scene: Scene, key: FeatureKey, materials: tuple[Material, ...]
    ) -> FrameInputs:
        """``scene``'s inputs for shaders built from ``key``; ``materials``: the
        prepared mesh's, one per object (``DrawData.materials``)."""
        origin = np.asarray(scene.camera.eye, np.float64)
        lights = shader_lights(scene.lights, key)
        clip_from_gpu = packing.clip_from_gpu(scene, origin)
        lut = color.gamma_lut(scene.output.gamma)
        bg = np.clip(np.asarray(scene.output.background, np.float64), 0.0, 1.0)
        return cls(
            origin=origin,
            clip_from_gpu=clip_from_gpu,
            frame=packing.pack_frame(scene, origin, len(lights), clip_from_gpu),
            lights=packing.pack_lights(lights, origin),
            n_lights=len(lights),
            materials=packing.pack_materials(materials),
            gamma_lut=lut,
            needs_lut=key.needs_gamma_pass,
            background=bg,
            background8=color.apply_lut(bg, lut),
        )

    def to_image(self, linear: np.ndarray) -> np.ndarray:
        """Linear RGB read back (float [H, W, 3]) as the 8-bit image, quantised and
        mapped exactly as the oracle does (:func:`gpu_shading.color.apply_lut`)."""
        if self.needs_lut:
            return color.apply_lut(linear, self.gamma_lut)
        return color.quantize(linear)  # gamma "none": the LUT is the identity


class ShadingInputs:
    """The buffers of the shading inputs on one renderer's :class:`.Resources`.

    ``keep``: how many content-cached buffers of each label stay (the most recent).
    """

    def __init__(self, res: Resources, keep: int = 8):
        self.res, self.keep = res, keep
        self._by_content: OrderedDict[bytes, wgpu.GPUBuffer] = OrderedDict()
        self._fixed: dict[str, wgpu.GPUBuffer] = {}
        self._written: dict[str, bytes] = {}
        self._placeholders: dict[tuple, wgpu.GPUBuffer] = {}

    def uniform(self, data: np.ndarray, label: str) -> wgpu.GPUBuffer:
        """A uniform buffer holding ``data``, shared by every frame that uploads the
        same bytes under ``label``."""
        return self._cached(data, U.UNIFORM, label)

    def storage(self, data: np.ndarray, label: str) -> wgpu.GPUBuffer:
        """A read-only storage buffer holding ``data``, shared likewise."""
        return self._cached(data, STORAGE, label)

    def _cached(self, data: np.ndarray, usage, label: str) -> wgpu.GPUBuffer:
        key = f"{label}:{int(usage)}:".encode() + np.ascontiguousarray(data).tobytes()
        buf = self._by_content.pop(key, None)
        if buf is None:
            buf = self.res.buffer_with(data, usage, label)
        self._by_content[key] = buf  # the most recent last
        while len(self._by_content) > self.keep * 4:
            self._by_content.popitem(last=False)
        return buf

    def fixed(self, name: str, size: int, usage) -> wgpu.GPUBuffer:
        """The buffer kept under ``name`` for data that changes from frame to frame
        (the frame uniform, the camera-relative lights): made once (re-made only to
        grow), written by :meth:`write`, so bind groups over it stay valid."""
        buf = self._fixed.get(name)
        if buf is None or buf.size < size:
            buf = self._fixed[name] = self.res.buffer(size, usage | U.COPY_DST, name)
            self._written.pop(name, None)
        return buf

    def write(self, name: str, data: np.ndarray | bytes, usage) -> wgpu.GPUBuffer:
        """:meth:`fixed` holding ``data``, written only when its bytes changed."""
        raw = data if isinstance(data, bytes) else np.ascontiguousarray(data).tobytes()
        buf = self.fixed(name, len(raw), usage)
        if self._written.get(name) != raw:
            self.res.device.queue.write_buffer(buf, 0, raw)
            self._written[name] = raw
        return buf

    def placeholder(self, usage, size: int = 16, slot: int = 0) -> wgpu.GPUBuffer:
        """A buffer bound where a shader built from the scene's key reads nothing:
        ``size`` bytes (a uniform array binds whole; a runtime-sized array of
        structs needs one element); ``slot``: read-write bindings may not share a
        buffer, so each takes its own."""
        key = (int(usage), size, slot)
        buf = self._placeholders.get(key)
        if buf is None:
            buf = self._placeholders[key] = self.res.buffer(size, usage, "unused")
        return buf


class PassTimer:
    """Timestamp queries around named passes (``timestamp-query``): a frame asks
    :meth:`writes` for each pass it begins, :meth:`resolve` after the last, and
    :meth:`times` after the submission; passes beyond the reserved count run
    untimed."""

    def __init__(self, device, res: Resources, enabled: bool):
        self.device, self.res, self.enabled = device, res, enabled
        self.n_queries = 0
        self.names: list[str] = []

    def reserve(self, n_passes: int) -> None:
        """Room for ``n_passes`` timed passes a frame (at most 2048)."""
        need = min(4096, 2 * n_passes)
        if self.enabled and need > self.n_queries:
            self.n_queries = need
            self.query_set = self.device.create_query_set(type="timestamp", count=need)
            self.query_buf = self.res.buffer(8 * need, U.QUERY_RESOLVE | U.COPY_SRC)
            self.query_staging = self.res.buffer(8 * need, MAP_READ)

    def start_frame(self) -> None:
        self.names = []

    def writes(self, name: str) -> dict | None:
        """The ``timestamp_writes`` of the next pass, named ``name`` (None untimed)."""
        if not (self.enabled and len(self.names) < self.n_queries // 2):
            return None
        i = len(self.names)
        self.names.append(name)
        return {
            "query_set": self.query_set,
            "beginning_of_pass_write_index": 2 * i,
            "end_of_pass_write_index": 2 * i + 1,
        }

    def resolve(self, encoder) -> None:
        """Record the resolution of this frame's queries into ``encoder``."""
        if self.enabled and self.names:
            n = 2 * len(self.names)
            encoder.resolve_query_set(self.query_set, 0, n, self.query_buf, 0)
            encoder.copy_buffer_to_buffer(
                self.query_buf, 0, self.query_staging, 0, 8 * n
            )

    def times(self) -> dict[str, float]:
        """Seconds per pass of the last frame, summed by name."""
        if not (self.enabled and self.names):
            return {}
        n = 2 * len(self.names)
        t = map_array(self.query_staging, 8 * n, np.uint64).astype(np.int64)
        out: dict[str, float] = {}
        for i, name in enumerate(self.names):
            out[name] = out.get(name, 0.0) + max(0, t[2 * i + 1] - t[2 * i]) * 1e-9
        return out


def check_output(
    gpu,
    source: str,
    width: int,
    height: int,
    *,
    buffers: tuple[tuple[str, int], ...] = (),
    bindings: tuple[tuple[str, int], ...] = (),
    hint: str = "",
) -> None:
    """Refuse an output the device cannot hold, naming ``output.size``: either side
    beyond ``max-texture-dimension-2d``; a buffer of ``buffers`` ((what needs, bytes))
    beyond ``max-buffer-size``; one of ``bindings`` beyond one storage binding
    (``max-storage-buffer-binding-size``, as ``gpu.limits`` reports it). ``hint``: a
    way out, added to the message."""
    W, H = width, height
    where = f"{source}: output.size = [{W}, {H}]"
    limit = int(gpu.limits.get("max-texture-dimension-2d", 8192))
    if W > limit or H > limit:
        raise SceneError(
            f"{where}: exceeds this device's max-texture-dimension-2d ({limit})"
        )
    checks = [("max-buffer-size", 1 << 28, b) for b in buffers]
    checks += [("max-storage-buffer-binding-size", 1 << 27, b) for b in bindings]
    for name, default, (what, need) in checks:
        have = int(gpu.limits.get(name, default))
        if need > have:
            raise SceneError(
                f"{where}: {what} {need} bytes, more than this device's {name} "
                f"({have}){hint}"
            )


def gbuffer(
    coverage: np.ndarray,
    depth: np.ndarray,
    triangle_id: np.ndarray | None = None,
    bary: np.ndarray | None = None,
) -> GBuffer:
    """The :class:`~gpu_shading.frame.GBuffer` of what a backend read back, empty
    pixels as the contract says: ``coverage`` bool [H, W]; ``depth`` [H, W] (z_ndc,
    any float type; inf where empty); ``triangle_id`` integer [H, W] (-1 where empty,
    and everywhere when None: an adapter without ``primitive-index``); ``bary``
    float [H, W, >= 3] (zero where empty; None where the backend has none)."""
    H, W = coverage.shape
    tri = (
        np.full((H, W), -1, np.int64)
        if triangle_id is None
        else np.where(coverage, triangle_id.astype(np.int64), -1)
    )
    if bary is not None:
        bary = np.where(coverage[..., None], bary[..., :3], 0.0).astype(np.float64)
    return GBuffer(
        coverage=coverage,
        depth=np.where(coverage, depth.astype(np.float64), np.inf),
        triangle_id=tri,
        bary=bary,
    )
