"""What the viewer and the notebook view can change, as data: a frozen
:class:`ViewState` (shading mode, reflection model, backend, orbit, ...), the pure
function :func:`scene_for` that turns it into a :class:`~gpu_shading.scene.Scene`, and
the input handlers (:func:`apply_key`, :func:`apply_drag`, :func:`apply_wheel`) that
make the next state. No window and no widget: the viewer (:mod:`gpu_shading.viewer`)
and the notebook (:mod:`gpu_shading.notebook`) show ``render(scene_for(state, base))``,
so any view can be reproduced headless, pixel for pixel.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .api import AUTO, BACKENDS, resolve_backend
from .errors import SceneError
from .fileinfo import map_materials, spell_out
from .scene import REFLECTION_MODELS, ReflectionModel, Scene
from .shading import INTERPOLATIONS, SHADING_MODES

__all__ = [
    "KEY_HELP",
    "ViewState",
    "apply_drag",
    "apply_key",
    "apply_wheel",
    "key_help",
    "orbit_eye",
    "rgba",
    "scene_for",
]

#: (keys, what they do): printed by ``H`` and at the top of the README section.
KEY_HELP = (
    ("drag (left button)", "orbit the camera around its target"),
    ("wheel", "zoom in / out"),
    ("1 / 2 / 3", "flat / Gouraud / Phong shading"),
    ("B", "Phong vs Blinn-Phong specular term (all materials)"),
    ("C", "next backend: reference, pipeline, compute (those that work)"),
    ("I", "perspective-correct vs screen-space interpolation"),
    ("+ / -", "shininess of all materials x1.25 / x0.8"),
    ("L", "lights: all, then each light alone"),
    ("S", "save a screenshot PNG (the headless render of this view)"),
    ("H", "print this help"),
    ("Esc / Q", "quit"),
)

#: One ``+`` multiplies every shininess by this, one ``-`` divides by it (x0.8).
SHININESS_STEP = 1.25
#: 1.25 ** 40 ~ 7500: beyond that the highlight is a single pixel or none.
MAX_SHININESS_STEPS = 40
#: Orbit speed: degrees of yaw / pitch per logical pixel dragged.
DEG_PER_PIXEL = 0.5
#: The eye stays this far from the poles of the orbit sphere (around ``camera.up``),
#: so the view direction never becomes parallel to ``up`` (look-at would degenerate).
MAX_ELEVATION_DEG = 85.0
#: One wheel notch (rendercanvas reports dy = +-100) scales the eye distance by this.
ZOOM_PER_NOTCH = 1.1
ZOOM_RANGE = (0.05, 20.0)


# --------------------------------------------------------------------------- state


@dataclass(frozen=True)
class ViewState:
    """Everything the viewer can change, relative to the scene file.

    ``size``: (width, height) of the render in pixels (the window's physical size);
    ``model``: ``None`` keeps each material's own specular model, otherwise ``"phong"``
    or ``"blinn"`` for all; ``shininess_steps``: every shininess is multiplied by
    ``1.25 ** shininess_steps``; ``light``: ``None`` for all lights, otherwise the index
    of the only light on; ``yaw_deg``, ``pitch_deg``, ``zoom``: the eye's orbit around
    ``camera.target`` relative to the scene's eye (see :func:`orbit_eye`).
    """

    size: tuple[int, int]
    backend: str = "reference"
    shading: str = "phong"
    interpolation: str = "perspective"
    model: str | None = None
    shininess_steps: int = 0
    light: int | None = None
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    zoom: float = 1.0

    def __post_init__(self):
        w, h = self.size
        if not (isinstance(w, int) and isinstance(h, int) and w >= 1 and h >= 1):
            raise ValueError(f"ViewState.size = {self.size!r}: two positive integers")
        if self.backend not in BACKENDS:
            raise ValueError(
                f"ViewState.backend = {self.backend!r}: must be one of "
                f"{', '.join(BACKENDS)}"
            )
        if self.shading not in SHADING_MODES:
            raise ValueError(
                f"ViewState.shading = {self.shading!r}: must be one of {SHADING_MODES}"
            )
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"ViewState.interpolation = {self.interpolation!r}: must be one of "
                f"{INTERPOLATIONS}"
            )
        if self.model is not None and self.model not in REFLECTION_MODELS:
            raise ValueError(
                f"ViewState.model = {self.model!r}: must be None or one of "
                f"{REFLECTION_MODELS}"
            )
        if not (math.isfinite(self.zoom) and self.zoom > 0):
            raise ValueError(f"ViewState.zoom = {self.zoom!r}: must be > 0")

    @classmethod
    def initial(
        cls,
        scene: Scene,
        backend: str = AUTO,
        size: tuple[int, int] | None = None,
    ) -> ViewState:
        """The state that shows ``scene`` as its file says (at ``size`` if given),
        on ``backend`` (``"auto"``: compute where a wgpu adapter is found, else
        reference)."""
        if size is None:
            size = (scene.output.width, scene.output.height)
        return cls(
            size=tuple(size),
            backend=resolve_backend(backend),
            shading=scene.shading.mode,
            interpolation=scene.shading.interpolation,
        )

    @property
    def shininess_scale(self) -> float:
        return SHININESS_STEP**self.shininess_steps

    def describe(self, scene: Scene) -> str:
        """One line: ``flat, blinn, perspective, lights all, n x1.00, reference``."""
        if self.light is None:
            lights = "lights all"
        else:
            lights = f"light {self.light} ({scene.lights[self.light].kind}) only"
        model = self.model or "own model"
        return (
            f"{self.shading}, {model}, {self.interpolation}, {lights}, "
            f"n x{self.shininess_scale:.2f}, {self.backend}"
        )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _orbit_frame(cam) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """(e1, e2, up, elevation0, distance) of the scene's eye around its target:
    ``eye - target = d (cos(el0) e1 + sin(el0) up)``, ``e2 = up x e1``."""
    offset = np.subtract(cam.eye, cam.target).astype(np.float64)
    d = float(np.linalg.norm(offset))
    up = _unit(np.asarray(cam.up, np.float64))
    o = offset / d
    el0 = math.asin(float(np.clip(o @ up, -1.0, 1.0)))
    horizontal = o - (o @ up) * up
    if np.linalg.norm(horizontal) < 1e-9:
        # Eye straight above/below the target (scene files reject this, Python-built
        # scenes may not): any horizontal direction is as good as another.
        horizontal = np.cross(up, [1.0, 0.0, 0.0])
        if np.linalg.norm(horizontal) < 1e-9:
            horizontal = np.cross(up, [0.0, 0.0, 1.0])
    e1 = _unit(horizontal)
    return e1, np.cross(up, e1), up, el0, d


def orbit_eye(
    cam, yaw_deg: float, pitch_deg: float, zoom: float
) -> tuple[float, float, float]:
    """The eye after orbiting ``cam.eye`` around ``cam.target``.

    Spherical coordinates about ``cam.up``: the azimuth turns by ``yaw_deg``, the
    elevation rises by ``pitch_deg`` (clamped to +-:data:`MAX_ELEVATION_DEG`), the
    distance is multiplied by ``zoom``. ``(0, 0, 1)`` gives the scene's eye back.
    """
    e1, e2, up, el0, d = _orbit_frame(cam)
    el = float(
        np.clip(
            el0 + math.radians(pitch_deg),
            -math.radians(MAX_ELEVATION_DEG),
            math.radians(MAX_ELEVATION_DEG),
        )
    )
    az = math.radians(yaw_deg)
    direction = math.cos(el) * (math.cos(az) * e1 + math.sin(az) * e2)
    direction = direction + math.sin(el) * up
    eye = np.asarray(cam.target, np.float64) + d * zoom * direction
    return tuple(float(x) for x in eye)


def scene_for(state: ViewState, base: Scene) -> Scene:
    """The scene that ``state`` shows: ``base`` with the state's changes applied.

    Pure: the same (state, base) always gives the same Scene, so
    ``render(scene_for(state, base), backend=state.backend)`` is what the window shows.
    """
    w, h = state.size
    scene = base.with_shading(mode=state.shading, interpolation=state.interpolation)
    scene = scene.with_output(width=w, height=h)
    if (state.yaw_deg, state.pitch_deg, state.zoom) != (0.0, 0.0, 1.0):
        eye = orbit_eye(base.camera, state.yaw_deg, state.pitch_deg, state.zoom)
        scene = scene.with_camera(eye=eye)
    if state.model is not None or state.shininess_steps != 0:
        scale = state.shininess_scale

        def change(m):
            if m.model == ReflectionModel.UNLIT:
                return m  # a mask or label colour: no lighting to change
            return dataclasses.replace(
                m, model=state.model or m.model, shininess=m.shininess * scale
            )

        objects = tuple(map_materials(obj, change) for obj in spell_out(scene).objects)
        scene = dataclasses.replace(scene, objects=objects)
    if state.light is not None:
        if not 0 <= state.light < len(base.lights):
            raise SceneError(
                f"ViewState.light = {state.light}: the scene has "
                f"{len(base.lights)} light(s)"
            )
        scene = dataclasses.replace(scene, lights=(base.lights[state.light],))
    return scene


# --------------------------------------------------------------------------- input


def apply_key(state: ViewState, key: str, base: Scene) -> ViewState:
    """The state after pressing ``key`` (a character); unchanged for keys that do not
    change the view (C, S, H and quitting are handled by the window)."""
    k = key.lower()
    modes = {"1": "flat", "2": "gouraud", "3": "phong"}
    if k in modes:
        return dataclasses.replace(state, shading=modes[k])
    if k == "b":
        current = state.model
        if current is None:
            # Flip relative to what the first material shows now.
            first = base.objects[0].material if base.objects else None
            current = getattr(first, "model", "phong")  # file materials: as phong
        return dataclasses.replace(
            state, model="blinn" if current == "phong" else "phong"
        )
    if k == "i":
        other = "screen" if state.interpolation == "perspective" else "perspective"
        return dataclasses.replace(state, interpolation=other)
    if k in ("+", "="):  # '=' is the unshifted '+' key on US layouts
        steps = min(state.shininess_steps + 1, MAX_SHININESS_STEPS)
        return dataclasses.replace(state, shininess_steps=steps)
    if k in ("-", "_"):
        steps = max(state.shininess_steps - 1, -MAX_SHININESS_STEPS)
        return dataclasses.replace(state, shininess_steps=steps)
    if k == "l" and base.lights:
        # all -> 0 -> 1 -> ... -> n-1 -> all
        nxt = 0 if state.light is None else state.light + 1
        return dataclasses.replace(
            state, light=None if nxt >= len(base.lights) else nxt
        )
    return state


def apply_drag(state: ViewState, dx: float, dy: float, base: Scene) -> ViewState:
    """Orbit by a drag of (dx, dy) logical pixels: dragging right turns the scene to
    the right (the eye moves left), dragging down tilts its top towards the viewer."""
    _, _, _, el0, _ = _orbit_frame(base.camera)
    lo = -MAX_ELEVATION_DEG - math.degrees(el0)
    hi = MAX_ELEVATION_DEG - math.degrees(el0)
    pitch = min(max(state.pitch_deg + DEG_PER_PIXEL * dy, lo), hi)
    yaw = (state.yaw_deg - DEG_PER_PIXEL * dx) % 360.0
    return dataclasses.replace(state, yaw_deg=yaw, pitch_deg=pitch)


def apply_wheel(state: ViewState, dy: float) -> ViewState:
    """Zoom by a wheel event (rendercanvas: dy = -100 per notch away from the user,
    which moves the eye closer)."""
    zoom = state.zoom * ZOOM_PER_NOTCH ** (dy / 100.0)
    return dataclasses.replace(state, zoom=min(max(zoom, ZOOM_RANGE[0]), ZOOM_RANGE[1]))


def key_help() -> str:
    width = max(len(k) for k, _ in KEY_HELP)
    return "\n".join(f"  {k:<{width}}  {what}" for k, what in KEY_HELP)


def rgba(image: np.ndarray) -> np.ndarray:
    """uint8 [H, W, 3] -> uint8 [H, W, 4] opaque: the bitmap context takes RGBA."""
    h, w, _ = image.shape
    out = np.empty((h, w, 4), np.uint8)
    out[..., :3] = image
    out[..., 3] = 255
    return out
