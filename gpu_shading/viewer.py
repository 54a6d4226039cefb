"""Minimal windowed viewer: ``gpu-shading view SCENE.toml [--backend B] [--size WxH]``.

What you should see: the scene in a window, exactly as ``gpu-shading render`` would
write it, because every frame *is* a headless render: the viewer keeps a small
frozen :class:`ViewState` (shading mode, reflection model, backend, orbit, ...), turns
it into a :class:`~gpu_shading.scene.Scene` with the pure function :func:`scene_for`,
calls :func:`gpu_shading.render` and shows the uint8 image unchanged (rendercanvas'
bitmap context, glfw window). There is no second renderer, so a screenshot (key
``S``) or ``render(scene_for(state, base))`` reproduces any view pixel for pixel.

Drag with the left button to orbit around the camera's target, use the wheel to zoom;
the keys are in :data:`KEY_HELP` (``H`` prints them). The window needs the optional
extra ``pip install 'gpu-shading[viewer]'`` (rendercanvas + glfw) and a display; without
a display it says how to render headless instead and exits with status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import re
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .api import BACKENDS, Renderer, available_backends
from .cli import parse_size
from .errors import DeviceError, MeshError, SceneError
from .frame import RenderResult
from .framing import load_scene_or_mesh
from .gpu.device import get_gpu
from .scene import INTERPOLATIONS, REFLECTION_MODELS, SHADING_MODES, Scene

__all__ = [
    "KEY_HELP",
    "ViewState",
    "apply_drag",
    "apply_key",
    "apply_wheel",
    "main",
    "orbit_eye",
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
        backend: str = "reference",
        size: tuple[int, int] | None = None,
    ) -> ViewState:
        """The state that shows ``scene`` as its file says (at ``size`` if given)."""
        if size is None:
            size = (scene.output.width, scene.output.height)
        return cls(
            size=tuple(size),
            backend=backend,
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
        objects = tuple(
            dataclasses.replace(
                obj,
                material=dataclasses.replace(
                    obj.material,
                    model=state.model or obj.material.model,
                    shininess=obj.material.shininess * scale,
                ),
            )
            for obj in scene.objects
        )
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
            current = base.objects[0].material.model if base.objects else "phong"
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


# --------------------------------------------------------------------------- window


class ViewerUnavailable(RuntimeError):
    """The window cannot open here (extra not installed, no display)."""


def _load_canvas():
    """rendercanvas' glfw canvas and loop, imported only when a window is wanted so
    that the rest of the package (and ``make demo``) never needs them."""
    try:
        import glfw  # noqa: F401  (the wheel bundles libglfw; fails without it)
        from rendercanvas.glfw import RenderCanvas, loop
    except ImportError as exc:
        raise ViewerUnavailable(
            "the viewer needs the optional extra [viewer] (rendercanvas + glfw): "
            f"pip install 'gpu-shading[viewer]'  ({exc})"
        ) from None
    return RenderCanvas, loop


def display_problem() -> str | None:
    """Why no window can open here, or None when glfw initialises."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "no display available (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    import glfw

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ok = glfw.init()
    if not ok:
        # glfw words its warnings "(65550) b'X11: Failed to open display :9'"
        why = "; ".join(
            re.sub(r"^\(\d+\) b?['\"](.*)['\"]$", r"\1", str(w.message)) for w in caught
        )
        why = why or "glfw.init() failed"
        return f"no display available ({why})"
    return None


def _rgba(image: np.ndarray) -> np.ndarray:
    """uint8 [H, W, 3] -> uint8 [H, W, 4] opaque: the bitmap context takes RGBA."""
    h, w, _ = image.shape
    out = np.empty((h, w, 4), np.uint8)
    out[..., :3] = image
    out[..., 3] = 255
    return out


def _next_free(folder: Path, stem: str) -> Path:
    for n in range(1, 10000):
        path = folder / f"{stem}-{n:03d}.png"
        if not path.exists():
            return path
    raise SceneError(f"{folder}: no free screenshot name {stem}-NNN.png left")


class Viewer:
    """Holds the current :class:`ViewState` and the one render that shows it.

    Only the latest result is kept (a resize or a key replaces it), so memory does not
    grow with the number of frames or window sizes seen.
    """

    def __init__(
        self,
        base: Scene,
        state: ViewState,
        shots_dir: Path,
        verbose: bool = False,
        out=sys.stdout,
    ):
        self.base, self.state = base, state
        self.shots_dir, self.verbose, self.out = shots_dir, verbose, out
        self.stem = Path(base.source).stem or "scene"
        self.canvas = None
        self.context = None
        self.result: RenderResult | None = None
        self.result_state: ViewState | None = None
        self.frame_ms = 0.0
        self.frames = 0
        self.renderers: dict[str, Renderer] = {}
        #: backend -> why it cannot be used here (missing or failed)
        self.unusable: dict[str, str] = {
            b: "not installed" for b in BACKENDS if b not in available_backends()
        }
        self._drag_from: tuple[float, float] | None = None

    def say(self, text: str) -> None:
        print(text, file=self.out, flush=True)

    # ---- rendering

    def result_for(self, state: ViewState) -> RenderResult:
        """The render of ``state``: the cached one, or a fresh headless render."""
        if state != self.result_state:
            t0 = time.perf_counter()
            if state.backend not in self.renderers:  # one per backend, kept for life
                self.renderers[state.backend] = Renderer(state.backend)
            renderer = self.renderers[state.backend]
            result = renderer.render(scene_for(state, self.base))
            self.frame_ms = (time.perf_counter() - t0) * 1000.0
            self.result, self.result_state = result, state
            self.frames += 1
            if self.verbose:
                # key=repr(value) for every field but size, so that a script (the
                # test) can rebuild the exact state with ast.literal_eval.
                fields = " ".join(
                    f"{f.name}={getattr(state, f.name)!r}"
                    for f in dataclasses.fields(state)
                    if f.name != "size"
                )
                w, h = state.size
                self.say(
                    f"frame {self.frames}: {w}x{h} {fields} ({self.frame_ms:.1f} ms)"
                )
        return self.result

    def title(self) -> str:
        return (
            f"gpu-shading view: {self.stem} | {self.state.describe(self.base)} | "
            f"{self.frame_ms:.1f} ms"
        )

    def draw(self) -> None:
        """rendercanvas draw callback: render at the window's current size."""
        w, h = self.canvas.get_physical_size()
        if (w, h) != self.state.size:
            self.state = dataclasses.replace(self.state, size=(int(w), int(h)))
        try:
            result = self.result_for(self.state)
        except Exception as exc:
            if self.state.backend == "reference":
                raise
            # A GPU backend that worked before failed now (e.g. at this size): say
            # why and fall back to the oracle rather than freezing the window.
            self._mark_unusable(self.state.backend, exc)
            self.state = dataclasses.replace(self.state, backend="reference")
            result = self.result_for(self.state)
        self.context.set_bitmap(_rgba(result.image))
        self.canvas.set_title(self.title())

    # ---- input

    def _mark_unusable(self, backend: str, exc: Exception) -> None:
        self.unusable[backend] = f"failed: {type(exc).__name__}: {exc}"
        self.say(f"backend {backend} {self.unusable[backend]}")

    def cycle_backend(self) -> None:
        """C: the next backend after the current one that renders this state."""
        order = list(BACKENDS)
        i = order.index(self.state.backend)
        for name in order[i + 1 :] + order[:i]:
            if name in self.unusable:
                continue
            candidate = dataclasses.replace(self.state, backend=name)
            try:
                self.result_for(candidate)
            except Exception as exc:  # a GPU backend that does not work here
                self._mark_unusable(name, exc)
                continue
            self.state = candidate
            self.say(f"backend: {name}")
            return
        others = ", ".join(
            f"{b}: {why}" for b, why in self.unusable.items() if b != self.state.backend
        )
        self.say(f"backend: {self.state.backend}, no other backend works ({others})")

    def screenshot(self) -> Path:
        """S: write the current state's headless image; print where."""
        import imageio.v3 as iio

        result = self.result_for(self.state)
        self.shots_dir.mkdir(parents=True, exist_ok=True)
        path = _next_free(self.shots_dir, self.stem).resolve()
        iio.imwrite(path, result.image)
        self.say(f"screenshot: {path}")
        self.say(f"  state: {self.state}")
        return path

    def on_char(self, event: dict) -> None:
        key = event.get("data", "")
        k = key.lower()
        if k == "q":
            self.canvas.close()
            return
        if k == "c":
            self.cycle_backend()
        elif k == "s":
            self.screenshot()
        elif k in ("h", "?"):
            self.say("keys:\n" + key_help())
        else:
            new = apply_key(self.state, key, self.base)
            if new == self.state:
                return
            self.state = new
            self.say(f"view: {new.describe(self.base)}")
        self.canvas.set_title(self.title())
        self.canvas.request_draw()

    def on_key_down(self, event: dict) -> None:
        # Printable keys arrive as "char" events (they know the layout: '+' is
        # shift-'=' on US keyboards); only Escape needs the key event.
        if event.get("key") == "Escape":
            self.canvas.close()

    def on_pointer_down(self, event: dict) -> None:
        if event.get("button") == 1:
            self._drag_from = (event["x"], event["y"])

    def on_pointer_up(self, event: dict) -> None:
        if event.get("button") == 1:
            self._drag_from = None

    def on_pointer_move(self, event: dict) -> None:
        if self._drag_from is None or 1 not in event.get("buttons", ()):
            return
        x0, y0 = self._drag_from
        self._drag_from = (event["x"], event["y"])
        self.state = apply_drag(self.state, event["x"] - x0, event["y"] - y0, self.base)
        self.canvas.request_draw()

    def on_wheel(self, event: dict) -> None:
        self.state = apply_wheel(self.state, event.get("dy", 0.0))
        self.canvas.request_draw()

    def attach(self, canvas) -> None:
        self.canvas = canvas
        self.context = canvas.get_context("bitmap")
        canvas.add_event_handler(self.on_char, "char")
        canvas.add_event_handler(self.on_key_down, "key_down")
        canvas.add_event_handler(self.on_pointer_down, "pointer_down")
        canvas.add_event_handler(self.on_pointer_up, "pointer_up")
        canvas.add_event_handler(self.on_pointer_move, "pointer_move")
        canvas.add_event_handler(self.on_wheel, "wheel")
        canvas.request_draw(self.draw)


# --------------------------------------------------------------------------- command


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="gpu-shading view",
        description="Windowed viewer: the headless render of an interactive view.",
        epilog="keys:\n" + key_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", help="scene file (TOML) or mesh file (.obj .ply ...)")
    p.add_argument("--backend", choices=list(BACKENDS), default="reference")
    p.add_argument("--size", type=parse_size, help="initial window size WxH")
    p.add_argument(
        "--screenshot-dir",
        default=".",
        help="where S writes SCENE-NNN.png (default: the current folder)",
    )
    p.add_argument(
        "-v", "--verbose", action="store_true", help="print a line per rendered frame"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Open the viewer; returns the exit status (0 closed normally, 2 cannot open)."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        base = load_scene_or_mesh(args.scene, size=args.size)  # a mesh: framed, lit
        state = ViewState.initial(base, backend=args.backend, size=args.size)
        RenderCanvas, loop = _load_canvas()
        problem = display_problem()
        if problem:
            raise ViewerUnavailable(
                f"{problem}, so no window can open. Render headless instead:\n"
                f"  gpu-shading render {args.scene} -o out.png"
            )
        # The window presents through wgpu (rendercanvas uploads the bitmap to a
        # texture). Creating the project's device first, before any backend or
        # rendercanvas touches wgpu, selects the adapter as the GPU backends do
        # (Vulkan only, no GL/EGL probing) and turns "no adapter" into DeviceError's
        # install hint.
        get_gpu()
        viewer = Viewer(base, state, Path(args.screenshot_dir), verbose=args.verbose)
        # Render once before the window opens: a scene or backend that cannot render
        # fails here with one clear line instead of inside the event loop.
        viewer.result_for(state)
    except (SceneError, MeshError, DeviceError, ViewerUnavailable) as exc:
        print(f"gpu-shading view: {exc}", file=sys.stderr)
        return 2
    viewer.say(f"gpu-shading view: {args.scene} ({viewer.title()}); press H for keys")
    canvas = RenderCanvas(
        size=state.size, title=viewer.title(), update_mode="ondemand", max_fps=60
    )
    viewer.attach(canvas)
    loop.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
