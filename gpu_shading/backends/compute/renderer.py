"""The compute backend's renderer: the raster stage, then shading per pixel.

After the raster stage (:mod:`.raster`) the shading passes remain::

    gather         per pixel: the background written, each covered pixel listed
                   (an unsplit mesh: each quad of four pixels that holds one)
    args_shade     the shade pass's indirect dispatch size from the list's length
    light_vertices Gouraud only: the illumination model at every vertex
    light_faces    flat only: the illumination model once per face (lecture 6.4)
    shade          per listed pixel, from the visibility buffer: barycentrics
                   recomputed from the snapped vertices (Gouraud, Phong, and the
                   extras), flat / Gouraud / Phong, quantize + gamma LUT into a packed
                   RGBA8 buffer; an unsplit mesh's shade_quads per listed quad,
                   straight into the packed RGB8 image
    pack_rgb       a split mesh's RGBA8 image packed into RGB8 (what is read back)

The shading passes are built from the scene's
:class:`~gpu_shading.features.FeatureKey` (override constants), cached per device and
key (gather, args_shade and pack_rgb are the same for every scene: once per device;
the shade pipeline also by whether the frame's faces may be clipped, by pixel or quad,
and whether a quad's pixels reuse a neighbour's triangle data);
inputs the key's shader never reads are not created (a 16-byte placeholder is bound).
``specialize=False`` takes the general path (every effect compiled in, uniforms
decide), bit-identical in output. Gather runs once per frame; each chunk of a split
mesh shades the listed pixels its faces won, so every pixel is written once, from the
same data an unsplit render reads.
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import SceneError
from ...features import key_for
from ...frame import OUTPUTS, RenderResult, ScreenTriangles
from ...gpu import packing
from ...gpu.cache import Compilation, device_cache
from ...gpu.device import Gpu, get_gpu
from ...gpu.inputs import FrameInputs, ShadingInputs, check_output
from ...gpu.inputs import gbuffer as gbuffer_from
from ...gpu.readback import map_array
from ...gpu.resources import MAP_READ, STORAGE, Resources, U
from ...mesh import DrawData, row_box
from ...scene import Scene
from ..prepared import PreparedMeshes
from .bindings import (
    N_COUNTERS,
    SHADE_PARAMS_DTYPE,
    TABLE_SIZE,
    VERTEX_BYTES,
    Shade,
)
from .chunks import Chunk, binding_limit
from .programs import (
    GATHER_KEY,
    TABLES_STORAGE,
    TABLES_UNIFORM,
    check_device,
    check_rule,
    check_size,
    gather_pipeline,
    gather_programs,
    raster_key,
    shade_key,
    shade_pipeline,
    shade_programs,
    shade_projection,
    shade_tables,
)
from .raster import (
    FAN_BITS,
    TILE_ROWS_SOFTWARE,
    WG,
    RasterStage,
    check_owned,
    may_clip,
)
from .texels import TexelTable, host_rows

#: Bytes of the uniform light table (and of the uniform placeholder: the largest of
#: the shade module's uniform arrays).
LIGHT_TABLE_BYTES = TABLE_SIZE * packing.LIGHT_DTYPE.itemsize
#: Pixels per invocation of compute/gather.wgsl's gather (GATHER_RUN there).
GATHER_RUN = 16
#: shade_quads reuses a neighbour's triangle data (compute/shade.wgsl REUSE) where the
#: output has at least this many pixels per face of the mesh (large triangles): it
#: saves time from about 200 pixels a face and costs time at 51 and fewer
#: (scripts/wgsl_ab.py on lavapipe (docs/performance.md, "Figures behind the code")).
REUSE_PIXELS = 128


def rgb_bytes(npx: int) -> int:
    """Bytes of the packed RGB8 image of ``npx`` pixels as pack_rgb writes it: three
    words per four pixels."""
    return 12 * -(-npx // 4)


class Backend:
    """The compute backend kept across frames of any scene.

    Keeps the device, the pipelines (cached per device and specialisation), one raster
    stage per output size with the mesh uploaded (re-uploaded only when the mesh or
    the camera origin changes), the output buffers, and the shading state of the last
    few scenes, so rendering a scene again allocates nothing.

    ``vis``: ``"auto"``, ``"atomic64"`` or ``"two-pass"`` (forces the 32-bit fallback);
    ``wide``: ``"auto"``, ``"i64"`` or ``"i32"`` (exact edge functions in pairs of i32,
    for adapters without ``shader-int64``; forces vis ``two-pass``);
    ``rule``: ``"auto"``, ``"exact"`` (the oracle's raster rule to the bit: float64
    transform and snapping, fixed-point depth; needs ``shader-f64`` and
    ``shader-int64``) or ``"float32"`` (the fallback ``auto`` picks without them);
    ``tile_rows``: pixels per invocation in the tile pass (default: 16 on a CPU
    adapter, 1 on a GPU); ``small``: (max pixels, max side) of a triangle rasterized
    by one invocation ((0, 0) sends every triangle through the tiles);
    ``owned_max``: large triangles per 16 x 16 tile rasterized without atomics
    (default: 2048 with the one-pass visibility, from the frame after the first one
    that has large triangles; a number: from the first frame; 0: every tile item with
    atomics);
    ``timestamps``: per-pass GPU times in the result's timings;
    ``gpu``: the adapter and device (default :func:`~gpu_shading.gpu.device.get_gpu`);
    ``specialize``: shading passes built from the scene's feature key (default) or
    the general path (False); ``count_hits``: the raster stages also count the
    triangles covering each pixel (overdraw: a closed mesh covers a pixel once per
    layer it crosses; read with ``stage(W, H).read_hits()`` after a frame with the
    G-buffer).
    """

    name = "compute"
    outputs = OUTPUTS
    #: Shading states kept (one per recently rendered scene).
    KEEP_FRAMES = 4

    def __init__(
        self,
        gpu: Gpu | None = None,
        *,
        vis: str = "auto",
        wide: str = "auto",
        tile_rows: int | None = None,
        small: tuple[int, int] | None = None,
        timestamps: bool = False,
        specialize: bool = True,
        count_hits: bool = False,
        rule: str = "auto",
        owned_max: int | None = None,
    ):
        self.gpu = gpu or get_gpu()
        self.device = self.gpu.device
        self.vis, self.wide = check_device(self.gpu, vis, wide)
        self.rule = check_rule(self.gpu, rule, self.wide)
        self.tile_rows, self.small = tile_rows, small
        self.owned_max = check_owned(owned_max, self.vis)
        self._owned_option = owned_max  # None: owned tiles once large triangles came
        self.timestamps, self.specialize = timestamps, specialize
        self.count_hits = (
            count_hits  # gpu_shading.testing: covering triangles per pixel
        )
        self.res = Resources(self.device)
        self._meshes = PreparedMeshes()
        self._stages: dict[tuple[int, int], RasterStage] = {}
        self._frames: list[tuple[tuple, _Frame]] = []
        self._bounds: list[tuple[DrawData, np.ndarray, np.ndarray]] = []
        self.inputs = ShadingInputs(self.res, keep=2 * self.KEEP_FRAMES)
        # The frame uniform and the uniform light table: camera-relative, so new with
        # every camera. One pair of buffers serves every frame, each writing its own
        # before it renders (_Frame.render), so that a viewer's new camera makes no
        # buffers and no bind group: shade_group's groups are shared by frames.
        self.frame_buf = self.inputs.fixed(
            "frame", packing.FRAME_DTYPE.itemsize, U.UNIFORM
        )
        self.lights_buf = self.inputs.fixed("lights", LIGHT_TABLE_BYTES, U.UNIFORM)
        self._shade_groups: dict[tuple, object] = {}
        # (mesh, mode, vertex colours, chunk) -> shading inputs (mesh_inputs)
        self._mesh_inputs: dict = {}
        # Bound where the scene's shaders read nothing: a 16-byte storage buffer for
        # the per-vertex and per-face inputs, one 64-byte struct for the storage
        # tables (a runtime-sized array binds at least one), a uniform buffer as
        # large as the largest uniform array (the tables, the LUT), and read-write
        # stand-ins, one each (read-write bindings may not share a buffer).
        self.placeholder = self.inputs.placeholder(STORAGE)
        self.texel_placeholder = TexelTable(self.res, 0, "rgba32float", "unused")
        self.table_placeholder = self.inputs.placeholder(STORAGE, 64)
        self.uniform_placeholder = self.inputs.placeholder(U.UNIFORM, LIGHT_TABLE_BYTES)
        self.scratch = [self.inputs.placeholder(STORAGE, 16, k) for k in (1, 2, 3, 4)]
        # The number of covered pixels gather lists, and the shade pass's indirect
        # dispatch size made from it.
        self.pix_count = self.res.buffer(16, STORAGE, "pix_count")
        self.shade_args = self.res.buffer(16, STORAGE | U.INDIRECT, "shade_args")
        gather = gather_programs(self.device)
        self.gather = gather.pipelines
        self.args_group = self.res.bind_group(gather.layouts[1], {0: self.shade_args})

    def stage(self, width: int, height: int) -> RasterStage:
        """The raster stage for one output size (made once)."""
        st = self._stages.get((width, height))
        if st is None:
            if len(self._stages) >= 2:  # keep the memory of two sizes at most
                self.forget_groups(self._stages.pop(next(iter(self._stages))))
            st = RasterStage(
                self.gpu, self.res, width, height, self.vis, self.count_hits,
                self.timestamps, self.tile_rows, self.small, self.wide, self.rule,
                self._owned_option,
            )  # fmt: skip
            self._stages[width, height] = st
        return st

    def frame(self, scene: Scene, draw: DrawData | None = None) -> _Frame:
        """The shading state for ``scene`` (kept for the last few scenes)."""
        check_size(self.gpu, scene)
        if draw is None:
            draw = self._meshes.get(scene)  # loaded again when a mesh file changed
        key = (scene, id(draw))  # a kept frame holds its draw, so ids stay unique
        for i, (k, f) in enumerate(self._frames):
            if k == key:
                self._frames.insert(0, self._frames.pop(i))
                return f
        f = _Frame(self, scene, draw)
        self._frames.insert(0, (key, f))
        del self._frames[self.KEEP_FRAMES :]
        return f

    def shade_group(self, layout, buffers: dict):
        """The shading bind group over ``buffers`` ({binding: buffer}), made once for
        every frame that binds the same buffers (the last few kept; the key holds its
        buffers, so their ids stay unique; a raster stage's are dropped with its
        buffers, :meth:`forget_groups`)."""
        key = (layout, *sorted(buffers.items(), key=lambda kv: int(kv[0])))
        group = self._shade_groups.pop(key, None)
        if group is None:
            group = self.res.bind_group(layout, buffers)
        self._shade_groups[key] = group
        while len(self._shade_groups) > 8 * self.KEEP_FRAMES:
            del self._shade_groups[next(iter(self._shade_groups))]
        return group

    def forget_groups(self, stage: RasterStage) -> None:
        """Drop the shading bind groups over ``stage``'s buffers (the stage is gone,
        or its buffers changed): they would keep its buffers alive; and the mesh
        inputs of chunks no stage has any more."""
        groups, vis = self._shade_groups, stage.vis_tex
        self._shade_groups = {
            k: g for k, g in groups.items() if dict(k[1:])[Shade.VIS] is not vis
        }
        alive = {ch for s in self._stages.values() for ch in s.chunks}
        for k in [k for k in self._mesh_inputs if k[-1] not in alive]:
            del self._mesh_inputs[k]

    def mesh_inputs(self, draw: DrawData, key, ch: Chunk, make) -> dict:
        """One chunk's per-vertex and per-face shading inputs for a mesh drawn in a
        mode (``make()`` builds them): the same for every scene drawing this mesh in
        this mode, so a moving camera makes them once."""
        mkey = (id(draw.geometry), key.shading, key.vertex_colors, ch)
        inputs = self._mesh_inputs.get(mkey)
        if inputs is None:
            inputs = self._mesh_inputs[mkey] = make()
        return inputs

    def bounds(self, draw: DrawData) -> tuple[np.ndarray, np.ndarray]:
        """The box of ``draw``'s vertices (world, float64 [3] each), kept for the last
        few meshes (a viewer's every frame is a new scene of the same mesh)."""
        for g, lo, hi in self._bounds:
            if g is draw.geometry:
                return lo, hi
        p = draw.positions
        lo, hi = row_box(p) if len(p) else (np.zeros(3),) * 2
        self._bounds = [(draw.geometry, lo, hi), *self._bounds[: self.KEEP_FRAMES - 1]]
        return lo, hi

    def render(
        self, scene: Scene, outputs=OUTPUTS, *, draw: DrawData | None = None
    ) -> RenderResult:
        """One frame of ``scene``, reading back ``outputs`` (the image always)."""
        f = self.frame(scene, draw)
        return f.render(linear="linear" in outputs, gbuffer="gbuffer" in outputs)

    def prepare(self, scene: Scene) -> DrawData:
        """The scene's draw data, prepared now (files read, normals) and kept for
        its next frame."""
        return self._meshes.get(scene)

    def warm(self, scene: Scene) -> None:
        """The raster stage for the scene's output size (its pipelines and
        buffers), made before the scene's first frame needs it; touches no
        prepared mesh, so it may run on one thread while :meth:`prepare` runs on
        another."""
        check_size(self.gpu, scene)
        self.stage(scene.output.width, scene.output.height)

    def compilations(self, scene: Scene | None = None) -> list[Compilation]:
        """The compute modules and pipelines compiled on this device (with
        ``scene``: the raster stage's and the shading passes' for its key)."""
        log = device_cache(self.device).compilations
        if scene is None:
            return [c for c in log if c.backend == "compute"]
        key = key_for(scene, self.specialize, self._meshes.get(scene).materials)
        projection = shade_projection(scene, key)
        tables = (TABLES_UNIFORM, TABLES_STORAGE)
        keys = {shade_key(self.wide, key, projection, t) for t in tables}
        keys.add(GATHER_KEY)
        rkeys = {st.programs.key for st in self._stages.values()}
        config = (self.vis, self.wide, self.count_hits, self._rows(), self.rule)
        rkeys.add(raster_key(*config, self.owned_max))
        return [c for c in log if c.key in keys or c.key in rkeys]

    def _rows(self) -> int:
        if self.tile_rows is not None:
            return self.tile_rows
        return TILE_ROWS_SOFTWARE if self.gpu.is_software else 1

    # Output buffers, shared by every frame (grown to the largest size rendered).
    def target(self, name: str, bytes_per_pixel: int, npx: int):
        return self.res.named(name, bytes_per_pixel * npx, STORAGE)

    def staging(self, name: str, size: int):
        return self.res.named(name + "_staging", size, MAP_READ)


class _Frame:
    """One scene's shading state on a kept :class:`Backend`: its uniforms, lights,
    materials, LUT and per-chunk shading inputs, and the bind groups over them."""

    def __init__(self, backend: Backend, scene: Scene, draw: DrawData):
        self.backend, self.scene, self.draw = backend, scene, draw
        self.res = backend.res
        self.device = backend.device
        self.width, self.height = W, H = scene.output.width, scene.output.height
        self.key = key = key_for(scene, backend.specialize, draw.materials)
        # Camera-relative coordinates on the GPU (gpu_from_world = translate(-eye), in
        # float64 before the cast, as for both backends): float32 stays precise near
        # the viewer however far from the world origin the scene lies.
        self.packed = fi = FrameInputs.pack(scene, key, draw.materials)
        self.origin = origin = fi.origin
        # In uniform buffers where both tables fit, else in storage buffers.
        self.tables = shade_tables(fi.n_lights, len(fi.materials))
        if self.tables == TABLES_STORAGE:
            limit = binding_limit(backend.gpu)
            for what, data in (("materials", fi.materials), ("lights", fi.lights)):
                if data.nbytes > limit:
                    raise SceneError(
                        f"{scene.source}: {len(data)} {what} need {data.nbytes} "
                        "bytes, more than this device's "
                        f"max-storage-buffer-binding-size ({limit})"
                    )
        self.stage = backend.stage(W, H)
        self.clip_from_gpu = fi.clip_from_gpu
        # The shade pass maps clipped fans' barycentrics only where a face may cross
        # a plane of raster rule 2; each frame's C_CLIP counter confirms it (render).
        lo, hi = backend.bounds(draw)
        self.clips = may_clip(lo - origin, hi - origin, self.clip_from_gpu, W, H)
        # An unsplit mesh shaded by quads of pixels (False: per pixel, as a split
        # one is; the same image), reusing a neighbour's triangle data where the
        # mesh's triangles are large (the same image again).
        self.quads = True
        self.reuse = W * H >= REUSE_PIXELS * max(draw.n_faces, 1)
        # Written into the backend's frame and light buffers before each render.
        self.frame_bytes = fi.frame.tobytes()
        self.lights_bytes = b""
        lut = fi.gamma_lut.astype(np.uint32)
        self.inputs = {
            **self._tables(fi.materials, fi.lights),
            Shade.LUT: backend.inputs.uniform(lut, "lut")
            if key.needs_gamma_pass
            else backend.uniform_placeholder,
        }
        self.projection = shade_projection(scene, key)
        prog = shade_programs(
            self.device, self.stage.wide, key, self.projection, self.tables
        )
        self.bgl, self.pipelines = prog.layouts[0], prog.pipelines
        self._chunk_inputs_cache: dict[Chunk, dict] = {}
        self._groups: dict = {}  # (chunk, extras, targets, generation) -> group
        self._mesh_key = (id(draw.geometry), origin.tobytes())

    def _tables(self, materials: np.ndarray, lights: np.ndarray) -> dict:
        """The buffers of the material and light bindings for this frame's TABLES:
        the tables in uniform buffers of TABLE_SIZE entries (placeholders for the
        storage pair), or in storage buffers (the backend's uniform placeholder for
        the uniform pair)."""
        b, res = self.backend, self.backend.res
        if self.tables == TABLES_UNIFORM:
            self.lights_bytes = packing.pad_rows(lights, TABLE_SIZE).tobytes()
            return {
                Shade.MATERIALS: b.inputs.uniform(
                    packing.pad_rows(materials, TABLE_SIZE), "materials"
                ),
                Shade.LIGHTS: b.lights_buf,
                Shade.MATERIALS_BIG: b.table_placeholder,
                Shade.LIGHTS_BIG: b.table_placeholder,
            }
        return {
            Shade.MATERIALS: b.uniform_placeholder,
            Shade.LIGHTS: b.uniform_placeholder,
            Shade.MATERIALS_BIG: res.buffer_with(materials, STORAGE),
            Shade.LIGHTS_BIG: res.buffer_with(lights, STORAGE),
        }

    def upload_mesh(self) -> None:
        """Make the stage hold this frame's mesh at this frame's origin (the same mesh
        seen from elsewhere: only its camera-relative positions are written again)."""
        st = self.stage
        if st.mesh_key != self._mesh_key:
            world = self.draw.positions
            same = st.mesh_key is not None and st.mesh_key[0] == self._mesh_key[0]
            if not (same and st.move_mesh(world, self.origin)):
                st.set_mesh(world - self.origin, self.draw.faces)
            st.mesh_key = self._mesh_key

    def chunk_inputs(self, ch: Chunk) -> dict:
        """The shading inputs of one chunk of the mesh (made once per chunk): its
        per-vertex and per-face data, indexed as its faces index them, and its
        ``Shade`` parameters."""
        if ch in self._chunk_inputs_cache:
            return self._chunk_inputs_cache[ch]
        n, m = ch.n_vertices, ch.n_faces
        shared = self.backend.mesh_inputs(
            self.draw, self.key, ch, lambda: self._mesh_inputs(ch)
        )
        inputs = dict(shared)
        sp = np.zeros(1, SHADE_PARAMS_DTYPE)
        sp["width"], sp["height"] = self.width, self.height
        sp["n_faces"], sp["n_vertices"], sp["face_base"] = m, n, ch.face_base
        # The background, and its 8-bit pixel as the oracle quantises it (float64).
        sp["background"] = self.packed.background
        rgb = self.packed.background8
        sp["background_rgba8"] = int.from_bytes(bytes([*rgb, 255]), "little")
        inputs[Shade.PARAMS] = self.backend.inputs.uniform(sp, "shade_params")
        self._chunk_inputs_cache[ch] = inputs
        return inputs

    def _mesh_inputs(self, ch: Chunk) -> dict:
        """A chunk's per-vertex and per-face shading inputs for this frame's mode."""
        draw, res, S, mode = self.draw, self.res, STORAGE, self.key.shading
        ids, faces = ch.vertex_ids, ch.face_range
        n, m = ch.n_vertices, ch.n_faces

        def per_vertex(a):
            return a if ids is None else a[ids]

        # One material: the shaders read table entry 0, no index (ONE_MATERIAL).
        indexed = not self.key.one_material

        # Read per pixel at the corners' indices: textures (texels.py). Each array
        # is asked for only where needed (the face normals are computed on first use
        # where the draw data has none: a smooth mode's).
        tables = {
            Shade.NORMALS: (
                mode.uses_vertex_normals,
                lambda: per_vertex(draw.normals),
                n,
            ),
            Shade.COLORS: (self.key.vertex_colors, lambda: per_vertex(draw.colors), n),
            Shade.FACE_NORMALS: (mode.per_face, lambda: draw.face_normals[faces], m),
        }
        inputs = {}
        for b, (needed, data, count) in tables.items():
            if not needed:
                inputs[b] = self.backend.texel_placeholder
                continue
            t = TexelTable(res, count, "rgba32float", b.name.lower())
            rows = host_rows(count, "rgba32float")
            rows[:count, :3] = data()
            t.write(self.device.queue, rows)
            inputs[b] = t
        make = {
            Shade.VERTEX_MATERIAL: (
                indexed and mode.per_vertex,  # light_vertices
                lambda: np.asarray(per_vertex(draw.vertex_material), np.uint32),
            ),
            Shade.FACE_MATERIAL: (
                indexed and not mode.per_vertex,
                lambda: np.asarray(draw.face_material[faces], np.uint32),
            ),
        }
        placeholder = self.backend.placeholder
        inputs |= {
            b: res.buffer_with(data(), S, b.name.lower()) if needed else placeholder
            for b, (needed, data) in make.items()
        }
        # Lit once per vertex (Gouraud) or once per face (flat), read per pixel from
        # its copy in a texture (encode copies it after the light pass).
        if mode.per_vertex or mode.per_face:
            count = n if mode.per_vertex else m
            lit = res.buffer(VERTEX_BYTES * max(count, 1), S, "lit")
            inputs[Shade.LIT] = lit
            inputs[Shade.LIT_TEX] = TexelTable(res, count, "rgba32float", "lit", lit)
        else:
            inputs[Shade.LIT] = self.backend.scratch[2]
            inputs[Shade.LIT_TEX] = self.backend.texel_placeholder
        return inputs

    def by_quads(self) -> bool:
        """Whether this frame is shaded by quads of four pixels straight into the
        packed RGB8 image: an unsplit mesh (a split one per pixel, a quad's pixels may
        be different chunks', into the RGBA8 image that pack_rgb packs)."""
        return self.quads and len(self.stage.chunks) == 1

    def _targets(self, extras: bool) -> dict:
        npx = self.width * self.height
        b = self.backend
        out = {
            Shade.RGB: b.res.named("rgb", rgb_bytes(npx), STORAGE),
            Shade.PIX_COUNT: b.pix_count,
        }
        if self.by_quads():
            # One list entry a quad, no RGBA8 image (the shaders never write it; a
            # small buffer stands in).
            out[Shade.IMAGE] = b.scratch[3]
            out[Shade.PIXELS] = b.target("pixels", 4, -(-npx // 4))
        else:
            out[Shade.IMAGE] = b.target("image", 4, npx)
            out[Shade.PIXELS] = b.target("pixels", 4, npx)
        if extras:
            out[Shade.LINEAR] = b.target("linear", 16, npx)
            out[Shade.BARY] = b.target("bary", 16, npx)
        else:
            # Without extras the shader never writes these; two small buffers stand
            # in (a buffer may not be bound twice as read_write).
            out[Shade.LINEAR], out[Shade.BARY] = b.scratch[0], b.scratch[1]
        return out

    def bind_groups(self, extras: bool) -> list[tuple[Chunk, object]]:
        """Upload this frame's mesh and raster parameters where the stage holds
        another's; each chunk's shading bind group, made once per buffer generation of
        the raster stage and set of output buffers."""
        st = self.stage
        self.upload_mesh()
        if st.sync_params(self.clip_from_gpu, self.scene.shading.cull_backfaces):
            self._groups = {}
            self.backend.forget_groups(st)
            live = set(st.chunks)
            for ch in [ch for ch in self._chunk_inputs_cache if ch not in live]:
                del self._chunk_inputs_cache[ch]
        targets = self._targets(extras)
        # The buffers themselves (not their ids): a key keeps its buffers alive, so
        # a grown buffer's id cannot be reused by another and match a stale group.
        tkey = tuple(targets.values())
        out = []
        for ch in st.chunks:
            # The stage's generation too: another frame of the same stage may have
            # grown this chunk's buffers in place (sync_params tells only the first).
            gkey = (ch, extras, tkey, st.generation)
            if gkey not in self._groups:
                buffers = {
                    Shade.FRAME: self.backend.frame_buf,
                    Shade.VIS: st.vis_tex,
                    Shade.TRIS: ch.tris,
                    Shade.SCREEN: ch.screen_tex,
                    Shade.VERT_Z: ch.vert_z_tex,
                    Shade.CLIP_BARY: ch.clip_bary,
                    Shade.SLOT0: ch.slot0,
                    Shade.FACES: ch.faces,
                    Shade.POSITIONS: ch.positions,
                    **targets,
                    **self.inputs,
                    **self.chunk_inputs(ch),
                }
                self._groups[gkey] = self.backend.shade_group(self.bgl, buffers)
            out.append((ch, self._groups[gkey]))
        return out

    def _check_extras(self) -> None:
        """Refuse (SceneError naming ``output.size``) linear colour and barycentrics
        that cannot be bound: 16 bytes per pixel each."""
        W, H = self.width, self.height
        check_output(
            self.backend.gpu,
            self.scene.source,
            W,
            H,
            bindings=(("the linear colour and barycentrics need, each,", 16 * W * H),),
            hint="; outputs=('image',) gives the 8-bit image alone",
        )

    def encode(self, extras: bool, gbuffer: bool):
        """The command buffer of one frame (raster stage, shading, copies) and where
        its read-back lands: (command buffer, (staging buffer, image bytes, total
        bytes)), the chunks' counters after the image."""
        st = self.stage
        chunk_groups = self.bind_groups(extras)
        enc = st.encoder()
        st.encode(enc)
        st.vis_tex.copy(enc)  # what gather and the shade pass read
        npx = self.width * self.height
        quads = self.by_quads()  # the chunks bind_groups bound
        name = shade_pipeline(self.key, extras, self.clips, quads, self.reuse)
        shade = self.pipelines[name]
        # The background written and the covered pixels (or quads) listed once; each
        # chunk shades the listed pixels its faces won.
        b = self.backend
        enc.clear_buffer(b.pix_count)
        first = chunk_groups[0][1]
        st.dispatch_with(
            enc, b.gather[gather_pipeline(extras, quads)], [first],
            -(-npx // (WG * GATHER_RUN)), "gather",
        )  # fmt: skip
        st.dispatch_with(
            enc, b.gather["args_shade"], [first, b.args_group], 1,
            "args_shade",
        )  # fmt: skip
        for ch, bg in chunk_groups:
            if "light_vertices" in self.pipelines:
                st.dispatch_with(
                    enc, self.pipelines["light_vertices"], [bg],
                    -(-ch.n_vertices // WG), "light_vertices",
                )  # fmt: skip
            if "light_faces" in self.pipelines:
                st.dispatch_with(
                    enc, self.pipelines["light_faces"], [bg],
                    -(-ch.n_faces // WG), "light_faces",
                )  # fmt: skip
            lit = self.chunk_inputs(ch)[Shade.LIT_TEX]
            if lit.source is not None:
                lit.copy(enc)  # for the shade pass
            st.dispatch_with(enc, shade, [bg], 0, "shade", indirect=(b.shade_args, 0))
        if not quads:
            st.dispatch_with(
                enc, b.gather["pack_rgb"], [first], -(-npx // (4 * WG)), "pack_rgb"
            )
        # The image and, after it, the chunks' counters in one staging buffer: one
        # read-back a frame (each map waits for the queue and copies out).
        size = rgb_bytes(npx)
        total = size + 4 * N_COUNTERS * len(st.chunks)
        staging = b.staging("rgb", total)
        src = b.res.named("rgb", size, STORAGE)
        enc.copy_buffer_to_buffer(src, 0, staging, 0, size)
        if extras:
            for name in ("linear", "bary"):
                src, n = b.target(name, 16, npx), 16 * npx
                enc.copy_buffer_to_buffer(src, 0, b.staging(name, n), 0, n)
        st.encode_readback(enc, vis=gbuffer, counters=(staging, size))
        return enc.finish(), (staging, size, total)

    def render(self, *, linear: bool = True, gbuffer: bool = True) -> RenderResult:
        """One frame. ``linear``: also read back the linear float colour (float32
        [H, W, 3]); ``gbuffer``: also coverage, depth, triangle id and barycentrics.
        With both off only the packed RGB8 image is read back."""
        t0 = time.perf_counter()
        extras = linear or gbuffer
        if extras:
            self._check_extras()
        b = self.backend
        # Written only where another frame's are in the buffers.
        b.inputs.write("frame", self.frame_bytes, U.UNIFORM)
        if self.lights_bytes:
            b.inputs.write("lights", self.lights_bytes, U.UNIFORM)
        frames = 0
        while True:
            frames += 1
            commands, (staging, size, total) = self.encode(extras, gbuffer)
            self.device.queue.submit([commands])
            raw = map_array(staging, total, np.uint8)
            if self.stage.overflowed(raw[size:].view(np.uint32)):
                continue  # grown or split: rendered again
            if not self.clips and self.stage.clipped():
                # may_clip's bound is conservative, so this is not expected; the
                # shader without the clipped-fan mapping would have shaded such
                # pixels wrongly: rendered again with it.
                self.clips = True
                continue
            break
        H, W = self.height, self.width
        t1 = time.perf_counter()
        image = raw[: 3 * H * W].reshape(H, W, 3)
        lin = gb = None
        if extras:
            lin4 = map_array(b.staging("linear", 16 * H * W), 16 * H * W, np.float32)
            lin = np.ascontiguousarray(lin4.reshape(H, W, 4)[..., :3])
        if gbuffer:
            covered, key, depth = self.stage.read_vis()
            b4 = map_array(b.staging("bary", 16 * H * W), 16 * H * W, np.float32)
            gb = gbuffer_from(covered, depth, key >> FAN_BITS, b4.reshape(H, W, 4))
        timings = {"frame": t1 - t0, "frames": frames}
        timings.update(self.stage.pass_times())
        return RenderResult(
            linear=lin,
            image=image,
            gbuffer=gb,
            backend="compute",
            timings=timings,
        )

    def bound_inputs(self, chunk: int = 0) -> dict[int, object]:
        """The shading inputs bound for one chunk of the mesh ({binding: buffer}): the
        shared ones (materials, lights, LUT) and the chunk's own."""
        self.upload_mesh()
        ch = self.stage.chunks[chunk]
        return {int(b): v for b, v in (self.inputs | self.chunk_inputs(ch)).items()}

    def screen_triangles(self) -> ScreenTriangles:
        """This frame's clipped, snapped and oriented triangles as the raster stage
        makes them (:meth:`RasterStage.screen_triangles`), to compare with the
        oracle's ``setup``."""
        self.upload_mesh()
        cull = self.scene.shading.cull_backfaces
        return self.stage.screen_triangles(self.clip_from_gpu, cull)

    def compilations(self) -> list[Compilation]:
        """The pipelines (and modules) this frame's raster stage and shading key use
        on this device -- compiled now or by an earlier renderer (cached)."""
        keys = {
            self.stage.programs.key,
            shade_key(self.stage.wide, self.key, self.projection, self.tables),
            GATHER_KEY,
        }
        return [c for c in device_cache(self.device).compilations if c.key in keys]


def render(
    scene: Scene, draw: DrawData | None = None, *, outputs=OUTPUTS, **options
) -> RenderResult:
    """A one-off render with a new :class:`Backend` (pipelines are cached per device;
    keep a :class:`gpu_shading.Renderer` to render again)."""
    return Backend(**options).render(scene, outputs, draw=draw)
