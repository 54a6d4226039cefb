"""Minimal windowed viewer: ``gpu-shading view SCENE.toml [--backend B] [--size WxH]``.

What you should see: the scene in a window, exactly as ``gpu-shading render`` would
write it, because every frame *is* a headless render: the viewer keeps a small
frozen :class:`~gpu_shading.viewstate.ViewState` (shading mode, reflection model,
backend, orbit, ...), turns it into a :class:`~gpu_shading.scene.Scene` with the pure
function :func:`~gpu_shading.viewstate.scene_for`,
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
import os
import re
import sys
import time
import warnings
from pathlib import Path

from .api import AUTO, BACKENDS, Renderer, available_backends
from .errors import DeviceError, MeshError, SceneError
from .frame import RenderResult
from .gpu.device import get_gpu
from .options import parse_size
from .scene import Scene
from .scene.toml import load_scene_or_mesh
from .viewstate import (
    KEY_HELP,
    ViewState,
    apply_drag,
    apply_key,
    apply_wheel,
    key_help,
    orbit_eye,
    rgba,
    scene_for,
)

__all__ = [
    "KEY_HELP",
    "ViewState",
    "Viewer",
    "apply_drag",
    "apply_key",
    "apply_wheel",
    "main",
    "orbit_eye",
    "scene_for",
]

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
        self.context.set_bitmap(rgba(result.image))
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
    p.add_argument(
        "--backend",
        choices=[AUTO, *BACKENDS],
        default=AUTO,
        help="auto (default): compute where a wgpu adapter is found, else reference",
    )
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
