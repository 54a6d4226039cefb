"""The public entry points: ``load_scene`` and ``render``."""

from __future__ import annotations

import importlib

from .errors import SceneError
from .limits import check_output, check_reference_work
from .reference import RenderResult
from .scene import SHADING_MODES, Scene, load_scene

#: backend name -> module implementing ``render(scene, draw=None) -> RenderResult``
BACKENDS = {
    "reference": "gpu_shading.reference",
    "pipeline": "gpu_shading.backends.pipeline",
    "compute": "gpu_shading.backends.compute",
}


def available_backends() -> list[str]:
    """Backends whose module exists in this installation."""
    out = []
    for name, mod in BACKENDS.items():
        if importlib.util.find_spec(mod) is not None:
            out.append(name)
    return out


def render(
    scene: Scene | str,
    backend: str = "reference",
    shading: str | None = None,
    size: tuple[int, int] | None = None,
    interpolation: str | None = None,
    **options,
) -> RenderResult:
    """Render a scene (a :class:`Scene` or a path to a TOML file).

    ``shading`` (flat|gouraud|phong), ``size`` (width, height) and ``interpolation``
    (perspective|screen) override the scene's settings. Extra ``options`` go to the
    backend. Returns a :class:`~gpu_shading.reference.RenderResult`.
    """
    if isinstance(scene, str) or hasattr(scene, "__fspath__"):
        scene = load_scene(scene)
    if shading is not None:
        if shading not in SHADING_MODES:
            raise SceneError(f"shading = {shading!r}: must be one of {SHADING_MODES}")
        scene = scene.with_shading(mode=shading)
    if interpolation is not None:
        if interpolation not in ("perspective", "screen"):
            raise SceneError(
                f"interpolation = {interpolation!r}: must be 'perspective' or 'screen'"
            )
        scene = scene.with_shading(interpolation=interpolation)
    if size is not None:
        w, h = size
        if not (isinstance(w, int) and isinstance(h, int) and w >= 1 and h >= 1):
            raise SceneError(f"size = {size!r}: must be two positive integers")
        scene = scene.with_output(width=w, height=h)
    if backend not in BACKENDS:
        raise SceneError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    if backend not in available_backends():
        raise SceneError(f"backend = {backend!r}: not available in this installation")
    # Work that cannot finish in reasonable time or memory is refused up front.
    check_output(scene.output.width, scene.output.height, backend, scene.source)
    if backend == "reference" and options.get("draw") is None:
        from .mesh import prepare

        options["draw"] = prepare(scene)
        check_reference_work(options["draw"], scene)
    mod = importlib.import_module(BACKENDS[backend])
    return mod.render(scene, **options)
