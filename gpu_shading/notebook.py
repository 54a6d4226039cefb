"""Jupyter support: comparisons shown side by side, inline animations, and an
interactive view with the viewer's toggles.

What you should see in a notebook:

- a :class:`~gpu_shading.frame.RenderResult` as the last expression of a cell shows
  its image with a caption (backend, mode, frame time, size) -- no import needed;
- ``compare(a, b)``: the two images and a magnified difference, side by side, with
  the comparison's numbers as the caption (:class:`Comparison`);
- ``row(r1, r2, ...)``: several renders side by side with their captions;
- ``animation(frames)``: a looping GIF inline (frames from
  :func:`gpu_shading.animate.turntable`);
- ``View(scene).widget()``: the scene on a rendercanvas canvas (jupyter_rfb) with
  buttons for the viewer's toggles -- shading mode, Phong/Blinn, interpolation,
  shininess, lights, backend -- and drag to orbit, wheel to zoom.

The interactive view needs the optional extra ``pip install 'gpu-shading[notebook]'``
(rendercanvas + jupyter_rfb, with ipywidgets); everything else needs only numpy and
imageio. Every frame of the view *is* a headless render of
``viewstate.scene_for(view.state, base)`` with one kept :class:`~gpu_shading.Renderer`
per backend, so what the widget shows can be reproduced pixel for pixel, and the
toggles can be exercised without a browser (``tests/integration/test_notebook.py``).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import os
from collections.abc import Sequence

import numpy as np

from . import compare as _compare
from . import viewstate
from .api import AUTO, Renderer, available_backends
from .frame import RenderResult, html_figure, png_bytes
from .scene import Scene
from .scene.toml import load_scene
from .shading import SHADING_MODES

#: Grey levels per 8-bit level of difference in the comparison's difference image.
DIFF_GAIN = 32


class Comparison:
    """Two renders (or uint8 images) and their difference, displayable in Jupyter.

    ``report``: the :class:`~gpu_shading.compare.CompareReport`
    (:func:`~gpu_shading.compare.compare_images`: framebuffer levels for two
    RenderResults with their linear colour, output levels otherwise);
    ``difference``: uint8 [H, W, 3],
    ``gain`` grey levels per level of difference, pixels not compared in blue.
    """

    def __init__(self, a, b, labels: Sequence[str] | None = None, gain: int = DIFF_GAIN,
                 edge_mask: np.ndarray | None = None):  # fmt: skip
        self.a, self.b = a, b
        # Framebuffer levels where both carry their linear colour; a kept renderer's
        # image-only result has none, and is compared as the 8-bit image.
        linear = all(
            isinstance(x, RenderResult) and x.linear is not None for x in (a, b)
        )
        pair = (a, b) if linear else (_image(a), _image(b))
        self.report = _compare.compare_images(*pair, edge_mask=edge_mask)
        self.gain = gain
        self.difference = _compare.difference_image(self.report, gain=gain)
        self.labels = tuple(labels) if labels else (_label(a, "a"), _label(b, "b"))

    @property
    def images(self) -> list[tuple[np.ndarray, str]]:
        return [
            (_image(self.a), self.labels[0]),
            (_image(self.b), self.labels[1]),
            (self.difference, f"difference x{self.gain}"),
        ]

    def caption(self) -> str:
        r = self.report
        return (
            f"max {r.max_abs} levels ({r.space}), {100 * r.fraction_over(1):.3f} % of "
            f"{r.compared} pixels > 1 level, PSNR {r.psnr:.1f} dB"
        )

    def strip(self) -> np.ndarray:
        """The three images side by side: uint8 [H, 3 W + 2 gaps, 3]."""
        return _hstack([im for im, _ in self.images])

    def _repr_html_(self) -> str:
        return html_figure(self.images, self.caption())

    def _repr_png_(self) -> bytes:
        return png_bytes(self.strip())

    def __repr__(self) -> str:
        return f"Comparison({self.labels[0]} vs {self.labels[1]}: {self.caption()})"


def compare(a, b, labels: Sequence[str] | None = None, **kw) -> Comparison:
    """:class:`Comparison` of ``a`` and ``b`` (RenderResults or uint8 images)."""
    return Comparison(a, b, labels, **kw)


class Row:
    """Several renders or images side by side, each with its caption."""

    def __init__(self, items: Sequence, labels: Sequence[str] | None = None):
        self.items = list(items)
        self.labels = list(labels) if labels else [_label(x, "") for x in self.items]

    def _repr_html_(self) -> str:
        return html_figure(list(zip(map(_image, self.items), self.labels, strict=True)))

    def _repr_png_(self) -> bytes:
        return png_bytes(_hstack([_image(x) for x in self.items]))


def row(*items, labels: Sequence[str] | None = None) -> Row:
    """``row(r1, r2, r3)``: the renders side by side with their captions."""
    return Row(items, labels)


class Animation:
    """Frames (uint8 [N, H, W, 3]) shown as a looping GIF inline."""

    def __init__(self, frames: np.ndarray, fps: float = 12, caption: str = ""):
        self.frames, self.fps, self.caption = np.asarray(frames, np.uint8), fps, caption

    def gif_bytes(self) -> bytes:
        import imageio.v3 as iio

        buf = io.BytesIO()
        iio.imwrite(
            buf, self.frames, extension=".gif", duration=1000 / self.fps, loop=0
        )
        return buf.getvalue()

    def _repr_html_(self) -> str:
        data = base64.b64encode(self.gif_bytes()).decode("ascii")
        cap = html.escape(self.caption)
        return (
            f"<figure style='margin:0'><img src='data:image/gif;base64,{data}'/>"
            f"<figcaption><small>{cap}</small></figcaption></figure>"
        )

    def _repr_png_(self) -> bytes:  # front ends without HTML: the first frame
        return png_bytes(self.frames[0])


def animation(frames: np.ndarray, fps: float = 12, caption: str = "") -> Animation:
    return Animation(frames, fps, caption)


def _image(x) -> np.ndarray:
    return x.image if isinstance(x, RenderResult) else np.asarray(x, np.uint8)[..., :3]


def _label(x, default: str) -> str:
    return x.caption() if isinstance(x, RenderResult) else default


def _hstack(images: Sequence[np.ndarray], gap: int = 4) -> np.ndarray:
    h = max(im.shape[0] for im in images)
    parts = []
    for k, im in enumerate(images):
        if k:
            parts.append(np.full((h, gap, 3), 255, np.uint8))
        pad = np.full((h, im.shape[1], 3), 255, np.uint8)
        pad[: im.shape[0]] = im[..., :3]
        parts.append(pad)
    return np.concatenate(parts, axis=1)


# ------------------------------------------------------------------ interactive view


class WidgetUnavailable(RuntimeError):
    """The interactive widget needs the [notebook] extra (rendercanvas, jupyter_rfb)."""


def _jupyter_canvas():
    try:
        import ipywidgets
        from rendercanvas.jupyter import RenderCanvas
    except ImportError as exc:
        raise WidgetUnavailable(
            "the interactive view needs the optional extra [notebook] (rendercanvas, "
            f"jupyter_rfb, ipywidgets): pip install 'gpu-shading[notebook]'  ({exc})"
        ) from None
    return RenderCanvas, ipywidgets


#: The lights dropdown's value for "every light on".
ALL_LIGHTS = -1


class View:
    """An interactive view of ``scene``: the viewer's :class:`~gpu_shading.viewstate.
    ViewState` and the one render that shows it.

    The toggle methods (:meth:`set_shading`, :meth:`toggle_model`,
    :meth:`toggle_interpolation`, :meth:`shininess`, :meth:`next_light`,
    :meth:`set_backend`, :meth:`orbit`, :meth:`zoom`) change the state and re-render;
    :attr:`result` is the render of the current state, and the widget (if made)
    shows it. Without the [notebook] extra everything but :meth:`widget` works.
    """

    def __init__(self, scene: Scene | str | os.PathLike, backend: str = AUTO,
                 size: tuple[int, int] | None = None):  # fmt: skip
        self.base = scene if isinstance(scene, Scene) else load_scene(scene)
        self.state = viewstate.ViewState.initial(self.base, backend=backend, size=size)
        self.renderers: dict[str, Renderer] = {}
        self.canvas = None
        self._widgets: dict = {}
        self._drag_from: tuple[float, float] | None = None
        self.result: RenderResult = self._render()

    # ---- state -> image

    def scene(self) -> Scene:
        """The scene the current state shows (``viewstate.scene_for``)."""
        return viewstate.scene_for(self.state, self.base)

    def _render(self) -> RenderResult:
        b = self.state.backend
        if b not in self.renderers:  # one per backend, kept for the view's life
            self.renderers[b] = Renderer(b)
        return self.renderers[b].render(self.scene())

    @property
    def image(self) -> np.ndarray:
        return self.result.image

    def set_state(self, state: viewstate.ViewState) -> RenderResult:
        """Show ``state``: re-render if it changed, update the widget."""
        if state != self.state:
            self.state = state
            self.result = self._render()
            self._sync()
        return self.result

    # ---- the toggles (the viewer's keys)

    def set_shading(self, mode: str) -> RenderResult:
        """1 / 2 / 3: flat, gouraud or phong."""
        if mode not in SHADING_MODES:
            raise ValueError(f"shading = {mode!r}: must be one of {SHADING_MODES}")
        return self.set_state(dataclasses.replace(self.state, shading=mode))

    def toggle_model(self) -> RenderResult:
        """B: Phong vs Blinn-Phong for every material."""
        return self.set_state(viewstate.apply_key(self.state, "b", self.base))

    def toggle_interpolation(self) -> RenderResult:
        """I: perspective-correct vs screen-space interpolation."""
        return self.set_state(viewstate.apply_key(self.state, "i", self.base))

    def shininess(self, steps: int) -> RenderResult:
        """+ / -: every shininess times ``1.25 ** steps`` (relative to the file)."""
        steps = int(np.clip(steps, -viewstate.MAX_SHININESS_STEPS,
                            viewstate.MAX_SHININESS_STEPS))  # fmt: skip
        return self.set_state(dataclasses.replace(self.state, shininess_steps=steps))

    def next_light(self) -> RenderResult:
        """L: all lights, then each light alone."""
        return self.set_state(viewstate.apply_key(self.state, "l", self.base))

    def set_light(self, index: int | None) -> RenderResult:
        return self.set_state(dataclasses.replace(self.state, light=index))

    def set_backend(self, backend: str) -> RenderResult:
        return self.set_state(dataclasses.replace(self.state, backend=backend))

    def orbit(self, dx: float, dy: float) -> RenderResult:
        """A drag of (dx, dy) pixels."""
        return self.set_state(viewstate.apply_drag(self.state, dx, dy, self.base))

    def zoom(self, dy: float) -> RenderResult:
        """A wheel event (dy = +-100 a notch)."""
        return self.set_state(viewstate.apply_wheel(self.state, dy))

    def describe(self) -> str:
        return f"{self.state.describe(self.base)} | {self.result.caption()}"

    # ---- the widget

    def widget(self):
        """An ipywidgets box: the toggles above a rendercanvas (jupyter_rfb) canvas
        that shows :attr:`result`; drag on it to orbit, wheel to zoom."""
        RenderCanvas, ipw = _jupyter_canvas()
        w, h = self.state.size
        self.canvas = RenderCanvas(size=(w, h), update_mode="ondemand")
        self._context = self.canvas.get_context("bitmap")
        self.canvas.request_draw(self._draw)
        self.canvas.add_event_handler(self._on_pointer, "pointer_down", "pointer_up",
                                      "pointer_move")  # fmt: skip
        self.canvas.add_event_handler(lambda e: self.zoom(e.get("dy", 0.0)), "wheel")
        # "all" is -1, not None: a Dropdown whose value is None shows a blank box.
        lights = [("all", ALL_LIGHTS)] + [
            (f"{i}: {light.kind}", i) for i, light in enumerate(self.base.lights)
        ]
        W = self._widgets
        W["shading"] = ipw.ToggleButtons(options=list(SHADING_MODES),
                                         value=self.state.shading,
                                         description="shading")  # fmt: skip
        W["model"] = ipw.Button(description="Phong / Blinn")
        W["interpolation"] = ipw.ToggleButtons(
            options=["perspective", "screen"], value=self.state.interpolation,
            description="interp.")  # fmt: skip
        W["shininess"] = ipw.IntSlider(
            value=self.state.shininess_steps, min=-viewstate.MAX_SHININESS_STEPS,
            max=viewstate.MAX_SHININESS_STEPS, description="n x1.25^")  # fmt: skip
        W["light"] = ipw.Dropdown(
            options=lights, value=self._light_value(), description="lights"
        )
        W["backend"] = ipw.Dropdown(options=available_backends(),
                                    value=self.state.backend,
                                    description="backend")  # fmt: skip
        W["status"] = ipw.Label(value=self.describe())
        W["shading"].observe(lambda c: self.set_shading(c["new"]), "value")
        W["model"].on_click(lambda _: self.toggle_model())
        W["interpolation"].observe(
            lambda c: self.set_state(
                dataclasses.replace(self.state, interpolation=c["new"])
            ),
            "value",
        )
        W["shininess"].observe(lambda c: self.shininess(c["new"]), "value")
        W["light"].observe(
            lambda c: self.set_light(None if c["new"] == ALL_LIGHTS else c["new"]),
            "value",
        )
        W["backend"].observe(lambda c: self.set_backend(c["new"]), "value")
        controls = ipw.VBox(
            [
                W["shading"],
                ipw.HBox([W["model"], W["interpolation"]]),
                ipw.HBox([W["shininess"], W["light"], W["backend"]]),
            ]
        )
        return ipw.VBox([controls, self.canvas, W["status"]])

    def frame(self) -> np.ndarray | None:
        """What the canvas shows now (uint8 [H, W, 4]), drawn on request as the
        browser would ask for it; None without a widget."""
        if self.canvas is None:
            return None
        self.canvas.get_frame()  # jupyter_rfb's pull: draws and presents
        return self.canvas._last_image

    def _light_value(self) -> int:
        """The lights dropdown's value: the light on alone, or ALL_LIGHTS."""
        return ALL_LIGHTS if self.state.light is None else self.state.light

    def _draw(self) -> None:
        self._context.set_bitmap(viewstate.rgba(self.result.image))

    def _sync(self) -> None:
        """Bring the widget up to date with the state (after a toggle)."""
        if self.canvas is None:
            return
        W, s = self._widgets, self.state
        for name, value in (
            ("shading", s.shading),
            ("interpolation", s.interpolation),
            ("shininess", s.shininess_steps),
            ("light", self._light_value()),
            ("backend", s.backend),
        ):
            if W[name].value != value:
                W[name].value = value  # its observer sees the same state: no render
        W["status"].value = self.describe()
        self.canvas.request_draw(self._draw)

    def _on_pointer(self, event: dict) -> None:
        kind = event.get("event_type")
        if kind == "pointer_down" and event.get("button") == 1:
            self._drag_from = (event["x"], event["y"])
        elif kind == "pointer_up":
            self._drag_from = None
        elif kind == "pointer_move" and self._drag_from is not None:
            x0, y0 = self._drag_from
            self._drag_from = (event["x"], event["y"])
            self.orbit(event["x"] - x0, event["y"] - y0)

    def _repr_html_(self) -> str:  # without the widget: the current image
        return self.result._repr_html_()


__all__ = [
    "Animation",
    "Comparison",
    "Row",
    "View",
    "WidgetUnavailable",
    "animation",
    "compare",
    "row",
]
