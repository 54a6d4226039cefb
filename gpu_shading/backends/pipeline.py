"""The render-pipeline backend: the scene drawn by a wgpu vertex + fragment pipeline
into an offscreen float target, read back and gamma-mapped exactly as the oracle does.

What runs where (lecture 6.4; WGSL in ``wgsl/pipeline/``):

* **Gouraud**: lighting in the vertex stage, the clamped colour interpolated.
* **Phong**: normal and vertex colour interpolated; the fragment stage renormalises
  the normal and lights the pixel at the world position. With perspective-correct
  interpolation that position is *unprojected* from the pixel centre and the
  fragment's depth (``world_at_fragment`` in ``pipeline/common.wgsl``) -- the same
  point as the interpolated one in exact arithmetic, without the float32 cancellation
  that interpolating corners 1e6 units away suffers; screen-space interpolation
  interpolates it (that is the lecture's point), like the other attributes.
* **Flat**: the face normal at the scene's flat sample point (centroid or first
  vertex). The draw is *de-indexed*: each face gets its own three vertices carrying the
  face's sample point, normal and colour (packed in float64 on the CPU, as the oracle
  computes them), and the colour is passed ``@interpolate(flat)``. Why not
  ``@interpolate(flat)`` on the shared indexed vertices alone: WebGPU's provoking
  vertex is always a face's first corner, and a corner shared by several faces can
  carry only one of their values; nor can a vertex stage see the other two corners to
  form the face normal or centroid. ``flat`` on top of de-indexing keeps the three
  identical values from being re-interpolated (which could round differently).
* All positions are camera-relative on the GPU (``packing``'s ``origin`` = the eye),
  so float32 stays precise near the viewer wherever the scene lies.

Specialisation (:mod:`gpu_shading.features`): the pipeline is built from the scene's
:class:`~gpu_shading.features.FeatureKey` -- the override constants of
``common/lighting.wgsl`` / ``common/lighting_loop.wgsl`` leave out the light kinds, the
specular term and model branch, attenuation and vertex colours the scene does not use --
and cached on that key; ``render(scene, specialize=False)`` takes the general path (one
loop over any lights, every term compiled in) for comparison: the two give bit-identical
images (``tests/gpu/test_specialization.py``). Gamma ``none`` skips the LUT
(``quantize`` alone). The Phong colour varying stays declared without vertex colours
(lavapipe drops it at link time; measured in docs/backends.md).

``shading.interpolation``: ``perspective`` -> ``@interpolate(perspective)``
(``pipeline/varyings_perspective.wgsl``); ``screen`` -> screen-space interpolation,
from one of two whole files (WGSL fixes interpolation per struct member):
``pipeline/varyings_screen.wgsl`` (default) passes ``a w`` and ``w``
perspective-interpolated and divides per fragment, which is exactly ``sum(b_i a_i)``
with screen-space barycentrics; ``pipeline/varyings_screen_linear.wgsl`` uses
``@interpolate(linear)``, which lavapipe (Mesa 22.3) turns into NaN on every triangle
its guard-band clipper cuts (seen on the grazing-plane and lights demo scenes), so it is
opt-in (``Renderer("pipeline", screen_varyings="linear")``).

Targets and readback:

* colour: ``rgba32float``, cleared to the background with alpha 0; fragments write
  alpha 1, so alpha is the coverage mask. Float32 rather than ``rgba16float`` because
  the 8-bit image is quantised from it: half floats have an 11-bit significand (steps
  of 1/2048 near 1), which would move values across the quantiser's rounding
  boundaries that the float32 shader result does not cross.
* triangle id: ``r32uint`` from ``@builtin(primitive_index)`` when the device has the
  ``primitive-index`` feature (lavapipe does), cleared to ``0xffffffff``.
* depth: ``depth32float``, compare ``less``, cleared to 1. The oracle breaks *exact*
  depth ties by the lower triangle index; ``less`` keeps the first fragment drawn,
  and WebGPU rasterises a draw's triangles in order, so exact float32 ties resolve
  the same way. Depths equal in float64 but not in float32 (or vice versa) can still
  resolve differently: the comparison treats a differing triangle id like coverage.

The 8-bit image: the float readback goes through :func:`gpu_shading.color.apply_lut`
on the CPU -- the very function ``reference.render`` uses -- rather than a GPU pass, so
quantisation and the LUT are identical by construction (a float32 re-implementation
could round differently at the quantiser's .5 boundaries; cost: docs/backends.md).
Readback rows are padded to 256 bytes for any width (``gpu.readback``).

A forced llvmpipe vector width (``LP_NATIVE_VECTOR_WIDTH=128``) once crashed this
backend's Gouraud/Phong draws with heap corruption: Mesa 22.3's on-disk shader cache
handed them code compiled at 256 bits. The shaders here are not the cause and do not
change for it; the workaround is a cache folder per width, chosen in ``gpu.device``
before the adapter exists (``_shader_cache_per_vector_width``; docs/backends.md,
"128-bit vectors").

Known differences from the oracle's raster rules: lavapipe snaps to its own sub-pixel
grid, applies its own fill rule and clips at its own guard band, so coverage may
differ at pixel centres within ~1/256 px of an edge
(``compare.edge_proximity_mask`` finds them). With screen-space interpolation, a
triangle crossing the *near* plane has no screen-space projection of its hidden
corner: the oracle interpolates linearly between the clipped polygon's vertices, the
homogeneous varyings extend the original triangle's plane; the two then differ (the
demo scenes do not cross the near plane).
"""

from __future__ import annotations

import time

import numpy as np
import wgpu

from ..features import FeatureKey, key_for
from ..frame import OUTPUTS, RenderResult
from ..gpu import packing, readback
from ..gpu.cache import Compilation, PipelineCache
from ..gpu.device import Gpu, get_gpu
from ..gpu.inputs import FrameInputs, PassTimer, ShadingInputs, check_output
from ..gpu.inputs import gbuffer as gbuffer_from
from ..gpu.resources import MAP_READ, Resources, U
from ..gpu.shaders import load
from ..mesh import DrawData
from ..scene import Scene
from .prepared import PreparedMeshes

COLOR_FORMAT = "rgba32float"
ID_FORMAT = "r32uint"
DEPTH_FORMAT = "depth32float"
#: Cleared triangle id: no triangle.
NO_TRIANGLE = 0xFFFFFFFF
#: On a software adapter a mesh of more triangles is drawn in parts of this many, each
#: part submitted on its own, the host waiting for part k - 1 once part k is submitted:
#: llvmpipe bins all of a draw's triangles into its scenes before it rasterizes them,
#: about 100 bytes a triangle (the 1.1M-triangle mesh's peak 659-703 MiB in one draw,
#: 565-570 in parts). Each part costs a render pass (the warm frame at 1.1M 361 ->
#: 419 ms, at 4.4M 940 -> 1,250; docs/performance.md, "Large meshes"). The parts draw
#: in order into the same targets (each after the first loads them), so the image and
#: the ties of equal depths are the same.
DRAW_PART = 131072

#: Entry file stem per (interpolation, screen_varyings choice): ``wgsl/pipeline/``
#: ``<stem>.wgsl``, ``<stem>_id.wgsl`` with the triangle-id target.
_VARYINGS = {
    "perspective": "pipeline/perspective",
    "screen": "pipeline/screen",
    "screen-linear": "pipeline/screen_linear",
}
SCREEN_VARYINGS = ("homogeneous", "linear")


def shader_file(varyings: str, triangle_id: bool) -> str:
    """The module's WGSL entry file (``gpu.shaders.load`` resolves its includes).

    ``varyings``: a key of ``_VARYINGS``: ``perspective``, ``screen`` (screen-space
    from perspective interpolation of a w and w) or ``screen-linear``
    (``@interpolate(linear)``).
    """
    return _VARYINGS[varyings] + ("_id.wgsl" if triangle_id else ".wgsl")


class Backend:
    """Keeps the device, the compiled pipelines and the GPU buffers and textures, and
    reuses them across frames of any scene: rendering the same scene again allocates
    nothing on the GPU.

    Pipelines are cached on what changes the shader or the pipeline state: the
    scene's :class:`~gpu_shading.features.FeatureKey` (which holds the shading mode,
    interpolation and culling; :func:`~gpu_shading.features.general_key` with
    ``specialize=False``), the varyings file and ``triangle_id``. Every shader module
    and pipeline created is recorded, with its compile time, in :attr:`cache`
    (:class:`~gpu_shading.gpu.cache.PipelineCache`).

    ``timestamps``: also measure the render pass on the GPU (``timestamp-query``),
    reported as ``timings["render_pass"]`` in seconds.

    ``screen_varyings`` picks how ``interpolation = "screen"`` is done:
    ``"homogeneous"`` (default: perspective interpolation of ``a w`` and ``w``, then a
    division, exact screen-space interpolation on every driver) or ``"linear"``
    (WGSL's ``@interpolate(linear)``, which lavapipe gets wrong -- NaN -- on
    triangles its guard-band clipper cuts; see
    ``wgsl/pipeline/varyings_screen.wgsl``).
    """

    name = "pipeline"
    outputs = OUTPUTS

    def __init__(
        self,
        gpu: Gpu | None = None,
        *,
        screen_varyings: str = "homogeneous",
        timestamps: bool = False,
        specialize: bool = True,
    ):
        if screen_varyings not in SCREEN_VARYINGS:
            raise ValueError(
                f"screen_varyings = {screen_varyings!r}: must be one of "
                f"{', '.join(SCREEN_VARYINGS)}"
            )
        self.screen_varyings = screen_varyings
        self.specialize = specialize
        self.gpu = gpu or get_gpu()
        self.device = self.gpu.device
        self.res = Resources(self.device)
        self.triangle_id = self.gpu.has("primitive-index")
        self.cache = PipelineCache()
        self.timestamps = timestamps and self.gpu.has("timestamp-query")
        self.timer = PassTimer(self.device, self.res, self.timestamps)
        self.timer.reserve(1)
        # Written at the end of each part but the last, by turns, mapped to wait for
        # the part before the one just submitted.
        self._part_done: list = []
        self._draw_part = self.res.buffer(16, U.UNIFORM | U.COPY_DST, "draw_part")
        self._first_face = 0  # what _draw_part holds (a new buffer is zeros)
        self.inputs = ShadingInputs(self.res)
        self._targets = None  # (size, colour, id, depth textures and views)
        self._bind_group = None
        self._bind_key = None
        self._geometry_key = None
        self._geometry_key_ref = None  # the DrawData the key was made for
        self._geometry = ()  # (vertex buffer, index buffer or None, vertex count)
        self._meshes = PreparedMeshes()
        self._bind_layout = self.device.create_bind_group_layout(
            entries=[
                {
                    "binding": 0,
                    "visibility": wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT,
                    "buffer": {"type": "uniform"},
                },
                *(
                    {
                        "binding": b,
                        "visibility": wgpu.ShaderStage.VERTEX
                        | wgpu.ShaderStage.FRAGMENT,
                        "buffer": {"type": "read-only-storage"},
                    }
                    for b in (1, 2)
                ),
                # The draw part's first face, for the triangle id
                # (pipeline/fragment_id.wgsl).
                {
                    "binding": 3,
                    "visibility": wgpu.ShaderStage.FRAGMENT,
                    "buffer": {"type": "uniform"},
                },
            ]
        )
        self._layout = self.device.create_pipeline_layout(
            bind_group_layouts=[self._bind_layout]
        )

    # ------------------------------------------------------------------ resources

    def _ensure_targets(self, width: int, height: int):
        if self._targets is not None and self._targets[0] == (width, height):
            return self._targets
        if self._targets is not None:
            for tex in self._targets[1:4]:
                if tex is not None:
                    tex.destroy()
        use = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC
        size = (width, height)
        col = self.res.texture("colour", size, COLOR_FORMAT, use)
        tid = (
            self.res.texture("triangle", size, ID_FORMAT, use)
            if self.triangle_id
            else None
        )
        dep = self.res.texture("depth", size, DEPTH_FORMAT, use)
        # Their views, made once: each frame (and each part of its draw) attaches them.
        views = tuple(None if t is None else t.create_view() for t in (col, tid, dep))
        self._targets = (size, col, tid, dep, views)
        return self._targets

    def _varyings(self, key: FeatureKey) -> str:
        if key.shading.per_face:
            return "perspective"  # flat varyings are the same in every file
        if key.interpolation == "screen" and self.screen_varyings == "linear":
            return "screen-linear"
        return key.interpolation

    def _module(self, varyings: str):
        mkey = ("module", varyings, self.triangle_id)
        label = f"pipeline-{varyings}"
        return self.cache.get(
            mkey,
            lambda: self.cache.timed(
                "pipeline",
                "module",
                label,
                mkey,
                lambda: self.device.create_shader_module(
                    label=label, code=load(shader_file(varyings, self.triangle_id))
                ),
            ),
        )

    def _pipeline(self, key: FeatureKey):
        varyings = self._varyings(key)
        pkey = (key, varyings, self.triangle_id)
        return self.cache.get(pkey, lambda: self._make_pipeline(key, varyings, pkey))

    def _make_pipeline(self, key: FeatureKey, varyings: str, pkey):
        mode = key.shading
        module = self._module(varyings)
        constants = key.constants()
        dtype = packing.FLAT_VERTEX_DTYPE if mode.per_face else packing.VERTEX_DTYPE
        targets = [{"format": COLOR_FORMAT}]
        if self.triangle_id:
            targets.append({"format": ID_FORMAT})
        label = f"pipeline-{mode}-{varyings}" + ("-general" if key.general else "")
        descriptor = dict(
            label=label,
            layout=self._layout,
            vertex={
                "module": module,
                "entry_point": f"vs_{mode}",
                "buffers": [packing.vertex_buffer_layout(dtype)],
                "constants": constants,
            },
            primitive={
                "topology": "triangle-list",
                # Front faces are counter-clockwise in NDC (reference.py, rule 5).
                "front_face": "ccw",
                "cull_mode": "back" if key.cull_backfaces else "none",
            },
            depth_stencil={
                "format": DEPTH_FORMAT,
                "depth_write_enabled": True,
                "depth_compare": "less",
            },
            multisample={"count": 1},
            fragment={
                "module": module,
                "entry_point": f"fs_{mode}",
                "targets": targets,
                "constants": constants,
            },
        )
        return self.cache.timed(
            "pipeline",
            "pipeline",
            label,
            pkey,
            lambda: self.device.create_render_pipeline(**descriptor),
            constants,
        )

    def prepare(self, scene: Scene) -> DrawData:
        """The scene's draw data, prepared now (files read, normals) and kept for
        its next frame."""
        return self._meshes.get(scene)

    def warm(self, scene: Scene) -> None:
        """The render targets for the scene's output size, made before its first
        frame needs them; touches no prepared mesh, so it may run on one thread
        while :meth:`prepare` runs on another."""
        self.check_size(scene)
        self._ensure_targets(scene.output.width, scene.output.height)

    def compilations(
        self, scene: Scene | None = None, specialize: bool | None = None
    ) -> list[Compilation]:
        """The compilations (module and pipeline) of this renderer; with ``scene``,
        those behind rendering it (made now or by an earlier frame; cached)."""
        if scene is None:
            return list(self.cache.compilations)
        spec = self.specialize if specialize is None else specialize
        key = key_for(scene, spec, self._meshes.get(scene).materials)
        varyings = self._varyings(key)
        tid = self.triangle_id
        keys = {(key, varyings, tid), ("module", varyings, tid)}
        return [c for c in self.cache.compilations if c.key in keys]

    # ------------------------------------------------------------------ frame

    def _upload_geometry(self, draw: DrawData, mode, flat_sample: str, origin):
        """Vertex (and index) buffers; re-packed only when the geometry (or the
        camera-relative origin) changes."""
        flat = mode.per_face
        key = (id(draw.geometry), flat, flat_sample if flat else None, tuple(origin))
        V = wgpu.BufferUsage.VERTEX
        if self._geometry_key == key and self._geometry_key_ref is draw.geometry:
            return
        if flat:
            flat_vertices = packing.pack_flat_vertices(draw, flat_sample, origin)
            vertices = self.res.upload("flat_vertices", flat_vertices, V)
            indices = None
        else:
            vertices = self.res.upload(
                "vertices", packing.pack_vertices(draw, origin), V
            )
            indices = self.res.upload(
                "indices", packing.pack_indices(draw), wgpu.BufferUsage.INDEX
            )
        self._geometry = (vertices, indices, 3 * draw.n_faces)
        self._geometry_key, self._geometry_key_ref = key, draw.geometry

    def _draw_parts(self, count: int) -> list[tuple[int, int]]:
        """(first vertex or index, count) of each draw of a frame: one, or on a
        software adapter parts of :data:`DRAW_PART` triangles."""
        step = 3 * DRAW_PART
        if not self.gpu.is_software or count <= step:
            return [(0, count)]
        return [(a, min(step, count - a)) for a in range(0, count, step)]

    def _finish_part(self, encoder, k: int) -> None:
        """Submit ``encoder`` (part ``k`` of a frame's draw), then wait until the
        device has run part k - 1 (a write to one of two small buffers, mapped): at
        most two parts' scenes at a time, and the device never waits for the host."""
        if not self._part_done:
            self._part_done = [self.res.buffer(4, MAP_READ, "part_done") for _ in "ab"]
        encoder.clear_buffer(self._part_done[k % 2])
        self.device.queue.submit([encoder.finish()])
        if k:
            readback.map_read(self._part_done[(k - 1) % 2], 4)

    def check_size(self, scene: Scene) -> None:
        """Raise SceneError naming ``output.size`` when the device cannot hold it:
        its textures, and the float colour's readback in one buffer."""
        W, H = scene.output.width, scene.output.height
        need = readback.texture_rows(W, 16) * H
        check_output(
            self.gpu, scene.source, W, H, buffers=(("the colour readback needs", need),)
        )

    def render(
        self,
        scene: Scene,
        outputs=OUTPUTS,
        *,
        draw: DrawData | None = None,
        specialize: bool | None = None,
    ) -> RenderResult:
        """Render ``scene`` (``draw``: its prepared DrawData, or None to prepare it
        here, kept while ``scene.objects`` stay the same). The linear colour is always
        read back (the 8-bit image is made from it); ``"gbuffer"`` in ``outputs``
        also reads back coverage, depth and (with primitive-index) the triangle id.
        ``specialize`` overrides the renderer's choice for this frame."""
        self.check_size(scene)
        gbuffer = "gbuffer" in outputs
        t0 = time.perf_counter()
        if draw is None:
            draw = self._meshes.get(scene)
        t1 = time.perf_counter()
        spec = self.specialize if specialize is None else specialize
        key = key_for(scene, spec, draw.materials)
        W, H = scene.output.width, scene.output.height
        mode = scene.shading.mode
        U, S = wgpu.BufferUsage.UNIFORM, wgpu.BufferUsage.STORAGE
        # Camera-relative (origin: the eye), lights grouped by kind as both the
        # general and the specialised loop sum them.
        fi = FrameInputs.pack(scene, key, draw.materials)
        frame = self.inputs.write("frame", fi.frame, U)
        lights = self.inputs.write("lights", fi.lights, S)
        mats = self.inputs.write("materials", fi.materials, S)
        self._upload_geometry(draw, mode, scene.shading.flat_sample, fi.origin)
        bind_key = (id(frame), id(lights), id(mats))
        if self._bind_key != bind_key:
            self._bind_group = self.device.create_bind_group(
                layout=self._bind_layout,
                entries=[
                    {"binding": b, "resource": {"buffer": buf, "offset": 0,
                                                "size": buf.size}}
                    for b, buf in enumerate((frame, lights, mats, self._draw_part))
                ],
            )  # fmt: skip
            self._bind_key = bind_key
        pipe = self._pipeline(key)
        _, col, tid, dep, (col_view, tid_view, dep_view) = self._ensure_targets(W, H)
        read_ids = gbuffer and tid is not None
        col_pitch = readback.texture_rows(W, 16)
        stage_col = self.res.named("stage_colour", col_pitch * H, MAP_READ)
        if gbuffer:
            stage_dep = self.res.named(
                "stage_depth", readback.texture_rows(W, 4) * H, MAP_READ
            )
        if read_ids:
            stage_tid = self.res.named(
                "stage_triangle", readback.texture_rows(W, 4) * H, MAP_READ
            )
        t2 = time.perf_counter()

        bg = fi.background
        attachments = [
            {
                "view": col_view,
                "clear_value": (float(bg[0]), float(bg[1]), float(bg[2]), 0.0),
                "load_op": "clear",
                "store_op": "store",
            }
        ]
        if tid is not None:
            attachments.append(
                {
                    "view": tid_view,
                    "clear_value": (NO_TRIANGLE, 0, 0, 0),
                    "load_op": "clear",
                    "store_op": "store",
                }
            )
        self.timer.start_frame()
        vertices, indices, count = self._geometry
        parts = self._draw_parts(count)
        self.timer.reserve(len(parts))  # a timed pass per part
        for k, (first, n) in enumerate(parts):
            encoder = self.device.create_command_encoder()
            timestamp_writes = {}
            if (writes := self.timer.writes("render_pass")) is not None:
                timestamp_writes["timestamp_writes"] = writes
            load = "clear" if k == 0 else "load"
            rpass = encoder.begin_render_pass(
                color_attachments=[{**a, "load_op": load} for a in attachments],
                depth_stencil_attachment={
                    "view": dep_view,
                    "depth_clear_value": 1.0,
                    "depth_load_op": load,
                    "depth_store_op": "store",
                },
                **timestamp_writes,
            )
            # Its first face, for the triangle id: written before its submission.
            if first // 3 != self._first_face:
                self._first_face = first // 3
                face = np.array([self._first_face, 0, 0, 0], np.uint32)
                self.device.queue.write_buffer(self._draw_part, 0, face)
            if n:
                rpass.set_pipeline(pipe)
                rpass.set_bind_group(0, self._bind_group)
                rpass.set_vertex_buffer(0, vertices)
                if indices is None:  # flat: de-indexed
                    rpass.draw(n, 1, first)
                else:
                    rpass.set_index_buffer(indices, "uint32")
                    rpass.draw_indexed(n, 1, first)
            rpass.end()
            if k + 1 < len(parts):
                self._finish_part(encoder, k)
        readback.copy_texture(encoder, col, stage_col, W, H, 16)
        if gbuffer:
            readback.copy_texture(encoder, dep, stage_dep, W, H, 4, aspect="depth-only")
        if read_ids:
            readback.copy_texture(encoder, tid, stage_tid, W, H, 4)
        self.timer.resolve(encoder)
        self.device.queue.submit([encoder.finish()])
        rgba = readback.unpad_rows(
            readback.map_read(stage_col, col_pitch * H), W, H, np.float32, 4
        )
        t3 = time.perf_counter()

        pass_times = self.timer.times()
        linear = np.ascontiguousarray(rgba[..., :3])
        coverage = rgba[..., 3] > 0.5
        image = fi.to_image(linear)
        gb = None
        if gbuffer:
            depth = readback.unpad_rows(
                readback.map_read(stage_dep, readback.texture_rows(W, 4) * H),
                W, H, np.float32, 1,
            )[..., 0]  # fmt: skip
            ids = None
            if read_ids:
                ids = readback.unpad_rows(
                    readback.map_read(stage_tid, readback.texture_rows(W, 4) * H),
                    W, H, np.uint32, 1,
                )[..., 0]  # fmt: skip
            # No barycentrics to give (no such builtin in WGSL): None, as the
            # hard-case tests expect of a backend without them.
            gb = gbuffer_from(coverage, depth, ids)
        t4 = time.perf_counter()
        return RenderResult(
            linear=linear,
            image=image,
            gbuffer=gb,
            backend="pipeline",
            timings={
                "prepare": t1 - t0,
                "upload": t2 - t1,
                "gpu": t3 - t2,
                "readback": t4 - t3,
                **pass_times,
            },
        )
