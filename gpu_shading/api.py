"""The public entry points: :class:`Renderer`, :func:`render` and :func:`load_scene`.

A :class:`Renderer` keeps one backend -- its device, compiled pipelines, GPU buffers
and prepared meshes -- across frames of any scene, and reads back only the outputs a
call asks for. :func:`render` uses one default renderer per backend (and options) and
process, so repeated calls cost what a kept renderer costs.

The default backend is ``"auto"``: the compute backend (its exact raster rule where
the device has float64 and int64 atomics) where a wgpu adapter is found, else the
float64 oracle (``"reference"``), which stays one argument away.

>>> r = Renderer(backend="compute")                        # doctest: +SKIP
>>> img = r.render(scene).image                            # 8-bit image only
>>> full = r.render(scene, outputs=("linear", "gbuffer"))  # doctest: +SKIP
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import time
from collections.abc import Iterable
from typing import Protocol

from .diagnose import warn_if_background_only
from .errors import DeviceError, SceneError, short_repr
from .frame import OUTPUTS, RenderResult, parse_outputs
from .mesh import DrawData
from .scene import Scene
from .scene.toml import load_scene, load_scene_or_mesh  # noqa: F401 (public)
from .scene.validate import validate
from .shading import INTERPOLATIONS, SHADING_MODES

#: backend name -> the module whose ``Backend`` class implements it
BACKENDS = {
    "reference": "gpu_shading.backends.reference",
    "pipeline": "gpu_shading.backends.pipeline",
    "compute": "gpu_shading.backends.compute",
}


class Backend(Protocol):
    """What every backend provides. ``render`` reads back at least ``outputs``
    (a frozenset of :data:`~gpu_shading.frame.OUTPUTS` names, ``image`` always among
    them) and fills the :class:`~gpu_shading.frame.GBuffer` contract."""

    name: str

    def render(self, scene: Scene, outputs: frozenset[str]) -> RenderResult: ...

    def prepare(self, scene: Scene) -> DrawData: ...

    def warm(self, scene: Scene) -> None: ...

    def compilations(self, scene: Scene | None = None) -> list: ...


def available_backends() -> list[str]:
    """Backends whose module exists in this installation."""
    return [n for n, mod in BACKENDS.items() if importlib.util.find_spec(mod)]


#: The backend that picks one: compute where a wgpu adapter is found, else reference.
AUTO = "auto"


@functools.cache
def _auto_choice() -> tuple[str, str]:
    """(backend, why) for ``backend = "auto"``, decided once per process. The device
    module (and wgpu, ~60 ms) is imported here, by name, so that a reference render
    does not pay for it."""
    device = importlib.import_module("gpu_shading.gpu.device")
    try:
        gpu = device.get_gpu()
    except DeviceError as exc:
        why = " ".join(str(exc).split())
        return "reference", f"no wgpu adapter ({why[:200]})"
    return "compute", f"adapter {gpu.info.get('device', '?')}"


def resolve_backend(name: str) -> str:
    """``name``, or for ``"auto"`` the backend it picks (compute where a wgpu adapter
    is found, else reference)."""
    if name == AUTO:
        return _auto_choice()[0]
    _backend_class(name)
    return name


def auto_reason() -> str:
    """Why ``backend = "auto"`` picked what it picked (``adapter llvmpipe ...``)."""
    return _auto_choice()[1]


def _backend_class(name: str):
    if name not in BACKENDS:
        raise SceneError(
            f"backend = {name!r}: must be one of {', '.join([AUTO, *BACKENDS])}"
        )
    cls = _backend_classes.get(name)
    if cls is None:
        if importlib.util.find_spec(BACKENDS[name]) is None:
            raise SceneError(f"backend = {name!r}: not available in this installation")
        cls = _backend_classes[name] = importlib.import_module(BACKENDS[name]).Backend
    return cls


#: The backend classes looked up so far (every render() asks, and finding the modules
#: again costs more than a frame of a small scene should spend on it
#: (docs/performance.md, "Figures behind the code")).
_backend_classes: dict[str, type] = {}


def effective_scene(
    scene: Scene | str,
    shading: str | None = None,
    size: tuple[int, int] | None = None,
    interpolation: str | None = None,
) -> Scene:
    """The scene as rendered: loaded if a path (a TOML scene, or a mesh file, which
    gets :func:`gpu_shading.framing.default_scene`), with ``shading``
    (flat|gouraud|phong), ``size`` (width, height) and ``interpolation``
    (perspective|screen) applied, and validated
    (:func:`gpu_shading.scene.validate.validate`: a scene built in Python gets the
    checks and defaults a scene file gets)."""
    if isinstance(scene, str) or hasattr(scene, "__fspath__"):
        # A mesh file gets its default scene; a fitted camera needs the final size.
        scene = load_scene_or_mesh(scene, size=size)
    elif not isinstance(scene, Scene):
        raise SceneError(
            f"scene = {short_repr(scene, 80)}: must be a gpu_shading.Scene or the "
            "path of a scene file (.toml) or a mesh file"
        )
    if shading is not None:
        if shading not in SHADING_MODES:
            raise SceneError(f"shading = {shading!r}: must be one of {SHADING_MODES}")
        scene = scene.with_shading(mode=shading)
    if interpolation is not None:
        if interpolation not in INTERPOLATIONS:
            raise SceneError(
                f"interpolation = {interpolation!r}: must be 'perspective' or 'screen'"
            )
        scene = scene.with_shading(interpolation=interpolation)
    if size is not None:
        w, h = size
        if not (isinstance(w, int) and isinstance(h, int) and w >= 1 and h >= 1):
            raise SceneError(f"size = {size!r}: must be two positive integers")
        scene = scene.with_output(width=w, height=h)
    return validate(scene)


def _rendered(impl, scene: Scene, outputs: frozenset[str]) -> RenderResult:
    """``impl.render`` with the result told its shading mode and the call's wall time
    (``timings["wall"]``, readback included): what a notebook caption shows."""
    t0 = time.perf_counter()
    result = impl.render(scene, outputs)
    result.timings.setdefault("wall", time.perf_counter() - t0)
    if result.mode is None:
        result.mode = str(scene.shading.mode)
    warn_if_background_only(scene, result)  # names the cause: nothing in view...
    return result


class Renderer:
    """A backend kept across frames.

    ``backend``: ``auto`` (compute where a wgpu adapter is found, else reference),
    ``reference``, ``pipeline`` or ``compute`` (``self.backend``: the one used;
    ``self.requested``: the one asked for); ``options`` go to the
    backend (GPU backends: ``specialize``, ``gpu``, ``timestamps``; compute also
    ``vis``, ``wide``, ``tile_rows``, ``small``, ``owned_max``; pipeline
    ``screen_varyings``).
    """

    def __init__(self, backend: str = AUTO, **options):
        self.requested = backend
        self.backend = backend = resolve_backend(backend)
        if self.requested == AUTO and backend == "reference" and options:
            raise SceneError(
                f"backend = 'auto' chose reference ({auto_reason()}), which takes no "
                f"options ({', '.join(sorted(options))} are for the GPU backends)"
            )
        self.options = dict(options)
        try:
            self._impl = _backend_class(backend)(**options)
        except TypeError as exc:
            raise SceneError(f"backend {backend!r}: {exc}") from None

    def render(
        self,
        scene: Scene | str,
        outputs: str | Iterable[str] = ("image",),
        *,
        shading: str | None = None,
        size: tuple[int, int] | None = None,
        interpolation: str | None = None,
    ) -> RenderResult:
        """Render ``scene`` (a :class:`Scene` or a TOML path) and read back
        ``outputs`` (``image``, ``linear``, ``gbuffer``; the image always).
        ``shading``, ``size`` and ``interpolation`` override the scene's."""
        scene = effective_scene(scene, shading, size, interpolation)
        return _rendered(self._impl, scene, parse_outputs(outputs))

    def prepare(self, scene: Scene | str) -> DrawData:
        """Read ``scene``'s mesh files and compute its normals now, as its next
        :meth:`render` would, and keep the result for it (and for every render of
        the same geometry: a moved camera, a new light or material). Returns the
        :class:`~gpu_shading.mesh.DrawData`."""
        return self._impl.prepare(effective_scene(scene))

    def warm(self, scene: Scene | str) -> None:
        """Make now what the scene's frames need that does not depend on its
        meshes -- the compute backend's raster stage for the output size (its
        pipelines and buffers), the pipeline backend's render targets -- so its
        first :meth:`render` finds them. It touches no prepared mesh: one thread
        may warm while another runs :meth:`prepare` (the command line does, while
        a large mesh's normals are computed)."""
        self._impl.warm(effective_scene(scene))

    def compilations(self, scene: Scene | None = None) -> list:
        """The modules and pipelines compiled for this renderer (with ``scene``: those
        rendering it uses); [] for the reference backend."""
        return self._impl.compilations(scene)

    def created(self) -> dict[str, int]:
        """The GPU buffers, bind groups and textures this renderer has created so
        far (a kept renderer that renders the same scene again creates none); {} for
        the reference backend."""
        res = getattr(self._impl, "res", None)
        return dict(res.created) if res is not None else {}

    def __repr__(self) -> str:
        return f"Renderer({self.backend!r})"


@functools.cache
def _default_renderer(backend: str, options: tuple) -> Renderer:
    return Renderer(backend, **dict(options))


def default_renderer(backend: str = AUTO, **options) -> Renderer:
    """The process's renderer for this backend and options (made on first use)."""
    backend = resolve_backend(backend)  # a clear error for a bad name, before caching
    try:
        key = tuple(sorted(options.items()))
        hash(key)
    except TypeError:  # an unhashable option (a Gpu): a renderer of its own
        return Renderer(backend, **options)
    return _default_renderer(backend, key)


def render(
    scene: Scene | str,
    backend: str = AUTO,
    shading: str | None = None,
    size: tuple[int, int] | None = None,
    interpolation: str | None = None,
    outputs: str | Iterable[str] = ("image",),
    **options,
) -> RenderResult:
    """Render a scene (a :class:`Scene`, a TOML scene file or a mesh file) with the
    process's default :class:`Renderer` for ``backend`` (default ``"auto"``: the
    compute backend where a wgpu adapter is found, else the oracle) and ``options``.

    Reads back ``outputs`` (default the 8-bit image); ``result.linear`` and
    ``result.gbuffer`` not asked for are rendered on first access. ``shading``
    (flat|gouraud|phong), ``size`` (width, height) and ``interpolation``
    (perspective|screen) override the scene's settings.
    """
    renderer = default_renderer(backend, **options)
    scene = effective_scene(scene, shading, size, interpolation)
    wanted = parse_outputs(outputs)
    result = _rendered(renderer._impl, scene, wanted)
    missing = any(result.loaded(name) is None for name in OUTPUTS)
    if missing and result._fetch is None:  # the reference backend has them all
        result._fetch = lambda: renderer._impl.render(scene, frozenset(OUTPUTS))
    return result
