"""The compute backend's compiled work: shader modules and pipelines, cached per
device and specialisation in :func:`~gpu_shading.gpu.cache.device_cache` (which records
compile times), and the adapter checks that choose the visibility scheme and the
wide-integer arithmetic."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import DeviceError
from ...features import FeatureKey
from ...gpu import inputs
from ...gpu.cache import device_cache
from ...gpu.device import Gpu
from ...gpu.resources import compute_layout
from ...gpu.shaders import load
from ...scene import Scene
from .bindings import ARGS_KINDS, RASTER_KINDS, SHADE_KINDS, TABLE_SIZE

#: Visibility-buffer schemes: ``auto`` picks ``atomic64`` where the adapter offers
#: ``shader-int64-atomic-min-max``, else ``two-pass``.
VIS_MODES = ("auto", "atomic64", "two-pass")
#: Exact wide integers for the edge functions: ``auto`` picks ``i64`` where the
#: adapter has ``shader-int64``, else ``i32`` (pairs of i32; identical results).
WIDE_MODES = ("auto", "i64", "i32")

#: Raster rules: ``exact`` is the oracle's to the bit (float64 transform and snapping,
#: fixed-point depth; needs ``shader-f64`` and ``shader-int64``), ``float32`` the
#: fallback (float32 transform, snapping and depth); ``auto`` picks exact where it can.
RULE_MODES = ("auto", "exact", "float32")

_VIS_FILE = {"atomic64": "vis64", "two-pass": "vis32"}
_WIDE_FILE = {"i64": "wide64", "i32": "wide32"}


def raster_entry(wide: str, vis: str, rule: str = "float32") -> str:
    """The raster module's WGSL entry file (``compute/raster_wide64_vis64.wgsl``,
    ``compute/raster_wide64_vis64_exact.wgsl``...)."""
    suffix = "_exact" if rule == "exact" else ""
    return f"compute/raster_{_WIDE_FILE[wide]}_{_VIS_FILE[vis]}{suffix}.wgsl"


def rule_needs(gpu: Gpu, wide: str = "i64") -> list[str]:
    """What the exact raster rule needs that this adapter (or ``wide``) lacks."""
    missing = [f for f in ("shader-f64", "shader-int64") if not gpu.has(f)]
    if wide == "i32" and "shader-int64" not in missing:
        missing.append("wide='i64'")
    return missing


def check_rule(gpu: Gpu, rule: str, wide: str) -> str:
    """Resolve the raster rule (``"exact"`` or ``"float32"``) for this adapter and
    wide-integer kind; refuse ``exact`` clearly where it cannot run."""
    if rule not in RULE_MODES:
        raise ValueError(f"rule = {rule!r}: must be one of {', '.join(RULE_MODES)}")
    missing = rule_needs(gpu, wide)
    if rule == "auto":
        return "float32" if missing else "exact"
    if rule == "exact" and missing:
        raise DeviceError(
            f"rule = 'exact' needs {' and '.join(missing)}; adapter "
            f"{gpu.info.get('device', '?')!r} lacks it (use rule='float32' or 'auto': "
            "float32 transform, snapping and depth)"
        )
    return rule


def rule_line(gpu: Gpu) -> str:
    """One line on the raster rule this adapter gets (``gpu-shading info``,
    ``--explain``)."""
    missing = rule_needs(gpu)
    if not missing:
        return (
            "exact (the oracle's to the bit: float64 transform and snapping, "
            "fixed-point depth)"
        )
    return (
        f"float32 fallback (lacks {', '.join(missing)}): float32 transform, "
        "snapping and depth; coverage is the oracle's given the same snapped "
        "vertices, a few pixels may show another triangle"
    )


def shade_entry(wide: str) -> str:
    """The shading module's WGSL entry file, e.g. ``compute/shade_wide64.wgsl``."""
    return f"compute/shade_{_WIDE_FILE[wide]}.wgsl"


def check_output(gpu: Gpu, width: int, height: int, source: str = "<scene>") -> None:
    """Raise SceneError naming ``output.size`` when the device cannot hold the output:
    its max-texture-dimension-2d (like the pipeline backend), and the visibility
    buffer (8 bytes a pixel) in one storage binding. The one size check of the
    compute backend."""
    need = ("the visibility buffer needs", 8 * width * height)
    inputs.check_output(gpu, source, width, height, bindings=(need,))


def check_size(gpu: Gpu, scene: Scene) -> None:
    """:func:`check_output` for a scene's output size."""
    check_output(gpu, scene.output.width, scene.output.height, scene.source)


def check_device(gpu: Gpu, vis: str, wide: str = "auto") -> tuple[str, str]:
    """Resolve the visibility scheme and the wide-integer kind (``"i64"`` or
    ``"i32"``) for this adapter; refuse clearly what it cannot do."""
    if vis not in VIS_MODES:
        raise ValueError(f"vis = {vis!r}: must be one of {', '.join(VIS_MODES)}")
    if wide not in WIDE_MODES:
        raise ValueError(f"wide = {wide!r}: must be one of {', '.join(WIDE_MODES)}")
    name = gpu.info.get("device", "?")
    has_i64 = gpu.has("shader-int64")
    if wide == "auto":
        wide = "i64" if has_i64 else "i32"
    if wide == "i64" and not has_i64:
        raise DeviceError(
            f"wide = 'i64' needs the adapter feature 'shader-int64'; adapter {name!r} "
            "lacks it (use wide='i32' or 'auto': exact edge functions in i32 pairs)"
        )
    has64 = gpu.has("shader-int64-atomic-min-max") and wide == "i64"
    if vis == "auto":
        vis = "atomic64" if has64 else "two-pass"
    if vis == "atomic64" and not has64:
        raise DeviceError(
            f"vis = 'atomic64' needs 'shader-int64' and 'shader-int64-atomic-min-max' "
            f"(and wide='i64'); adapter {name!r} lacks them (use vis='two-pass' or "
            "'auto')"
        )
    return vis, wide


@dataclass(frozen=True)
class Programs:
    """Compiled pipelines and the bind group layouts they were made with."""

    layouts: tuple
    pipelines: dict
    module: object = None
    #: Pipeline layouts by name (raster: ``"g0"`` group 0, ``"g01"`` groups 0 and 1).
    pipeline_layouts: dict | None = None
    key: tuple = ()


def pipeline(device, layout, module, entry: str, constants=None, *, key=None,
              label: str | None = None):  # fmt: skip
    """A compute pipeline, its creation timed into the device's PipelineCache."""
    stage = {"module": module, "entry_point": entry}
    if constants:
        stage["constants"] = constants
    return device_cache(device).timed(
        "compute",
        "pipeline",
        label or entry,
        key,
        lambda: device.create_compute_pipeline(
            label=label or entry, layout=layout, compute=stage
        ),
        constants,
    )


def _module(device, label: str, code: str, key):
    return device_cache(device).timed(
        "compute",
        "module",
        label,
        key,
        lambda: device.create_shader_module(label=label, code=code),
    )


def tiles_entry(rule: str) -> str:
    """The owned-tile module's WGSL entry file (``compute/tiles.wgsl`` has the
    float32 rule, ``compute/tiles_exact.wgsl`` the exact one)."""
    return "compute/tiles_exact.wgsl" if rule == "exact" else "compute/tiles.wgsl"


def raster_key(vis: str, wide: str, count_hits: bool, tile_rows: int,
               rule: str = "float32", owned_max: int = 0) -> tuple:  # fmt: skip
    return ("raster", vis, wide, count_hits, tile_rows, rule, owned_max)


def raster_programs(device, vis: str, wide: str, count_hits: bool, tile_rows: int,
                    rule: str = "float32", owned_max: int = 0) -> Programs:  # fmt: skip
    """The geometry and raster pipelines for one configuration (cached per device);
    ``owned_max`` > 0 (one-pass visibility only): tiles with at most that many large
    triangles can be rasterized by ``raster_owned`` (compute/tiles.wgsl, with
    ``bin_large_owned`` listing them); those two are compiled on first use."""
    key = raster_key(vis, wide, count_hits, tile_rows, rule, owned_max)
    return device_cache(device).get(
        key,
        lambda: _make_raster_programs(
            device, key, vis, wide, count_hits, tile_rows, rule, owned_max
        ),
    )


def _make_raster_programs(
    device, key, vis, wide, count_hits, tile_rows, rule, owned_max
) -> Programs:
    code = load(raster_entry(wide, vis, rule))
    module = _module(device, "compute_raster", code, key)
    bgl0 = compute_layout(device, RASTER_KINDS)
    bgl1 = compute_layout(device, ARGS_KINDS)
    pl0 = device.create_pipeline_layout(bind_group_layouts=[bgl0])
    pl01 = device.create_pipeline_layout(bind_group_layouts=[bgl0, bgl1])
    hits = {"COUNT_HITS": 1} if count_hits else {}
    rows = {"TILE_ROWS": tile_rows}

    def pipe(layout, entry, constants=None, label=None, mod=module):
        return pipeline(device, layout, mod, entry, constants, key=key, label=label)

    p = {"transform": pipe(pl0, "transform")}
    for name in ("args_clip", "args_bins", "args_tiles"):
        p[name] = pipe(pl01, name)
    # These rasterize (small triangles inline, or tiles): depth / one-pass key. setup
    # stores every triangle's record for the two-pass id pass (raster_small), else
    # only the large ones'; "setup_records" stores them all for
    # gpu_shading.testing.ComputeProbe.screen_triangles.
    setup = {"VIS_PASS": 0, **hits}
    p["setup"] = pipe(pl0, "setup", {**setup, "RECORD_ALL": int(vis == "two-pass")})
    p["clip"] = pipe(pl0, "clip", setup)
    p["bin_large"] = pipe(pl0, "bin_large", {"OWNED_MAX": 0})
    p["raster_tiles"] = pipe(pl0, "raster_tiles", {"VIS_PASS": 0, **hits, **rows})
    every = {**setup, "RECORD_ALL": 1}
    lazy = {"setup_records": lambda: pipe(pl0, "setup", every, "setup_records")}
    if owned_max:
        constants = {"OWNED_MAX": owned_max}

        def owned():
            tiles = _module(device, "compute_tiles", load(tiles_entry(rule)), key)
            c = {**constants, **hits, **rows}
            return pipe(pl0, "raster_owned", c, mod=tiles)

        lazy["bin_large_owned"] = lambda: pipe(
            pl0, "bin_large", constants, "bin_large_owned"
        )
        lazy["raster_owned"] = owned
    if vis == "two-pass":
        p["raster_small_id"] = pipe(
            pl0, "raster_small", {"VIS_PASS": 1}, "raster_small_id"
        )
        p["raster_tiles_id"] = pipe(
            pl0, "raster_tiles", {"VIS_PASS": 1, **rows}, "raster_tiles_id"
        )
    pipelines = LazyPipelines(lazy)
    pipelines.update(p)
    return Programs((bgl0, bgl1), pipelines, module, {"g0": pl0, "g01": pl01}, key)


#: compute/shade.wgsl's PROJECTION: the camera's, or the Frame uniform decides.
PROJECTION_PERSPECTIVE, PROJECTION_ORTHOGRAPHIC, PROJECTION_UNIFORM = 0, 1, 2


def shade_projection(scene: Scene, key: FeatureKey) -> int:
    """The PROJECTION constant for ``scene``: its camera's on the specialised path
    (the perspective shader then reads no corner positions per pixel), decided by the
    uniform on the general path."""
    if key.general:
        return PROJECTION_UNIFORM
    if scene.camera.projection == "orthographic":
        return PROJECTION_ORTHOGRAPHIC
    return PROJECTION_PERSPECTIVE


#: compute/shade_bindings.wgsl's TABLES: lights and materials in uniform buffers of
#: TABLE_SIZE entries, or (a scene with more) in storage buffers.
TABLES_UNIFORM, TABLES_STORAGE = 0, 1


def shade_tables(n_lights: int, n_materials: int) -> int:
    """The TABLES constant for tables of these sizes."""
    fits = max(n_lights, n_materials) <= TABLE_SIZE
    return TABLES_UNIFORM if fits else TABLES_STORAGE


def shade_constants(
    key: FeatureKey,
    extras: bool,
    projection: int = PROJECTION_UNIFORM,
    tables: int = TABLES_UNIFORM,
    clipped: bool = True,
    reuse: bool = False,
) -> dict[str, int]:
    """Every override constant of the shading module for ``key``: the lighting ones
    (:meth:`FeatureKey.constants`) and compute/shade.wgsl's own (``clipped``: the
    frame may have clipped fans; ``reuse``: shade_quads reuses a neighbour's triangle
    data)."""
    return {
        "PROJECTION": projection,
        "TABLES": tables,
        "CLIPPED": int(clipped),
        "REUSE": int(reuse),
        **key.constants(),
        "MODE": key.shading.index,
        "PERSPECTIVE": int(key.interpolation == "perspective"),
        "FLAT_CENTROID": int(key.flat_sample != "first_vertex"),
        "GAMMA_LUT": int(key.needs_gamma_pass),
        "EXTRAS": int(extras),
    }


def shade_key(
    wide: str,
    key: FeatureKey,
    projection: int = PROJECTION_UNIFORM,
    tables: int = TABLES_UNIFORM,
) -> tuple:
    return ("shade", wide, key, projection, tables)


def shade_programs(
    device,
    wide: str,
    key: FeatureKey,
    projection: int = PROJECTION_UNIFORM,
    tables: int = TABLES_UNIFORM,
) -> Programs:
    """Shading pipelines for one feature key, projection and table kind (cached per
    device)."""
    ckey = shade_key(wide, key, projection, tables)
    return device_cache(device).get(
        ckey, lambda: _make_shade_programs(device, wide, key, ckey, projection, tables)
    )


def shade_pipeline(
    key: FeatureKey,
    extras: bool,
    clipped: bool,
    quads: bool = False,
    reuse: bool = False,
) -> str:
    """The name of the shade pass's pipeline in :func:`shade_programs`: per quad of
    pixels into the packed RGB8 image (``quads``, an unsplit mesh; ``reuse``: a
    neighbour's triangle data reused, for large triangles) or per pixel, the extras
    written or not, the clipped-fan mapping compiled out where the frame has no
    clipped faces and the key is specialised (the general path keeps every
    branch)."""
    name = "shade_quads" if quads else "shade"
    name += "_reuse" if quads and reuse else ""
    name += "_extras" if extras else ""
    return name if clipped or key.general else name + "_unclipped"


def _shade_layouts(device) -> tuple:
    """The shading modules' bind group layouts (group 0, and group 1 of the
    ``args_shade`` pass) and pipeline layouts over them, made once per device: the
    gather passes and every shading key's passes bind the same groups."""

    def make():
        bgl = compute_layout(device, SHADE_KINDS)
        bgl1 = compute_layout(device, ARGS_KINDS)
        return (
            (bgl, bgl1),
            device.create_pipeline_layout(bind_group_layouts=[bgl]),
            device.create_pipeline_layout(bind_group_layouts=[bgl, bgl1]),
        )

    return device_cache(device).get(("shade_layouts",), make)


def _make_shade_programs(
    device, wide: str, key: FeatureKey, ckey, projection: int, tables: int
) -> Programs:
    code = load(shade_entry(wide))
    module = _module(device, "compute_shade", code, ckey)
    layouts, layout, _ = _shade_layouts(device)

    def pipe(entry, extras, label, clipped=True, reuse=False):
        c = shade_constants(key, extras, projection, tables, clipped, reuse)
        return pipeline(device, layout, module, entry, c, key=ckey, label=label)

    # shade_pipeline's names: per pixel or per quad (reusing a neighbour's data or
    # not), with the extras or not, with the clipped-fan mapping or (specialised keys
    # only) without it.
    make = {}
    for quads, reuse in ((False, False), (True, False), (True, True)):
        for extras in (False, True):
            for clipped in (True, False) if not key.general else (True,):
                name = shade_pipeline(key, extras, clipped, quads, reuse)
                entry = "shade_quads" if quads else "shade"
                make[name] = lambda e=entry, x=extras, n=name, c=clipped, r=reuse: pipe(
                    e, x, n, c, r
                )
    if key.needs_vertex_lighting:
        make["light_vertices"] = lambda: pipe("light_vertices", False, "light_vertices")
    if key.shading.per_face:
        make["light_faces"] = lambda: pipe("light_faces", False, "light_faces")
    return Programs(layouts, LazyPipelines(make))


#: The key of :func:`gather_programs` in the device cache.
GATHER_KEY = ("gather",)


def gather_pipeline(extras: bool, quads: bool) -> str:
    """The name of the gather pass's pipeline in :func:`gather_programs`: pixels or
    (``quads``) quads listed, the extras' background written or not."""
    return "gather" + ("_quads" if quads else "") + ("_extras" if extras else "")


def gather_programs(device) -> Programs:
    """The passes around every shade pass (compute/gather.wgsl): ``gather`` (pixels
    or quads listed, the extras' background written or not: :func:`gather_pipeline`)
    and ``args_shade`` before it, ``pack_rgb`` after the per-pixel one; the same for
    every scene, compiled once per device (each on first use)."""
    return device_cache(device).get(GATHER_KEY, lambda: _make_gather_programs(device))


def _make_gather_programs(device) -> Programs:
    module = _module(device, "compute_gather", load("compute/gather.wgsl"), GATHER_KEY)
    layouts, layout, layout01 = _shade_layouts(device)

    def pipe(entry, layout, label, constants=None):
        return pipeline(
            device, layout, module, entry, constants, key=GATHER_KEY, label=label
        )

    make = {
        gather_pipeline(extras, quads): lambda e=extras, q=quads: pipe(
            "gather", layout, gather_pipeline(e, q), {"EXTRAS": int(e), "QUADS": int(q)}
        )
        for extras in (False, True)
        for quads in (False, True)
    }
    make |= {
        "args_shade": lambda: pipe("args_shade", layout01, "args_shade"),
        "pack_rgb": lambda: pipe("pack_rgb", layout, "pack_rgb"),
    }
    return Programs(layouts, LazyPipelines(make), module, key=GATHER_KEY)


class LazyPipelines(dict):
    """Pipelines by name, each created on first use: a frame that reads back only
    the 8-bit image never compiles the shade pass with the extras (its compile is a
    visible part of a first frame on lavapipe: docs/performance.md, "Figures behind
    the code").
    ``name in`` says whether the name can be made."""

    def __init__(self, make: dict):
        super().__init__()
        self._make = make

    def __missing__(self, name: str):
        pipeline = self[name] = self._make[name]()
        return pipeline

    def __contains__(self, name) -> bool:
        return name in self._make or super().__contains__(name)
