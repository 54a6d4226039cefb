"""The public entry points: ``load_scene`` and ``render``."""

from __future__ import annotations

import importlib

from .diagnose import warn_if_background_only
from .errors import SceneError
from .framing import load_scene_or_mesh
from .reference import RenderResult
from .scene import SHADING_MODES, Scene, load_scene  # noqa: F401 (public entry point)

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
    """Render a scene (a :class:`Scene`, a path to a TOML file, or a path to a mesh
    file, which gets :func:`gpu_shading.framing.default_scene`).

    ``shading`` (flat|gouraud|phong), ``size`` (width, height) and ``interpolation``
    (perspective|screen) override the scene's settings. Extra ``options`` go to the
    backend. Returns a :class:`~gpu_shading.reference.RenderResult`.
    """
    if isinstance(scene, str) or hasattr(scene, "__fspath__"):
        # A mesh file gets its default scene; a fitted camera needs the final size.
        scene = load_scene_or_mesh(scene, size=size)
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
    mod = importlib.import_module(BACKENDS[backend])
    result = mod.render(scene, **options)
    warn_if_background_only(scene, result)  # names the cause: nothing in view, ...
    return result
