"""What a frame is: the raster constants every backend shares and the results it
returns (:class:`RenderResult`, :class:`GBuffer`, :class:`ScreenTriangles`).

Every backend fills the same types; where a backend cannot give a field the type says
so (``GBuffer.bary`` is None for the pipeline backend, which has no barycentrics
builtin; ``GBuffer.triangle_id`` is -1 everywhere where the adapter lacks
``primitive-index``).
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from .errors import SceneError

#: Fractional bits of the snapped window coordinates (raster rule 4).
SUBPIXEL_BITS = 8
SUBPIXEL = 1 << SUBPIXEL_BITS
#: The guard band extends this many pixels beyond each side of the viewport.
GUARD_PX = 8192


def guard(width: int, height: int) -> tuple[float, float]:
    """(G_x, G_y) of the guard-band planes: 1 + 2 GUARD_PX / size, rounded to float32
    (so that G w is exact in float64 for a float32 w)."""
    return (
        float(np.float32(1.0 + 2.0 * GUARD_PX / width)),
        float(np.float32(1.0 + 2.0 * GUARD_PX / height)),
    )


def plane_distances(v: np.ndarray, g: tuple[float, float]) -> np.ndarray:
    """Signed distances [..., 6] of clip-space points v [..., 4] (float32 values) to
    near z >= 0, far z <= w, x >= -G_x w, x <= G_x w, y >= -G_y w, y <= G_y w; in
    float64, where each is one rounded sum of exact terms (its sign is exact)."""
    x, y, z, w = v[..., 0], v[..., 1], v[..., 2], v[..., 3]
    gx, gy = g
    return np.stack([z, w - z, x + gx * w, gx * w - x, y + gy * w, gy * w - y], axis=-1)


#: What a render can read back: the 8-bit image, the linear float colour, the G-buffer.
OUTPUTS = ("image", "linear", "gbuffer")


def parse_outputs(outputs: str | Iterable[str]) -> frozenset[str]:
    """``"image"`` or an iterable of :data:`OUTPUTS` names -> a frozenset (the image
    is always included: every backend produces it)."""
    names = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    for name in names:
        if name not in OUTPUTS:
            raise SceneError(
                f"outputs = {name!r}: must be one of {', '.join(map(repr, OUTPUTS))}"
            )
    return frozenset(names) | {"image"}


@dataclass(frozen=True)
class GBuffer:
    """Per-pixel raster output.

    coverage: bool [H, W]; depth: float64 [H, W] (z_ndc, inf where empty);
    triangle_id: int64 [H, W] (global face index, -1 where empty -- and everywhere on a
    pipeline adapter without ``primitive-index``);
    bary: float64 [H, W, 3] barycentrics in the original triangle, as interpolated
    (perspective-correct or screen-space per the scene), or None (pipeline backend).
    """

    coverage: np.ndarray
    depth: np.ndarray
    triangle_id: np.ndarray
    bary: np.ndarray | None


def png_bytes(image: np.ndarray) -> bytes:
    """``uint8 [H, W, 3|4]`` -> the bytes of a PNG file."""
    import imageio.v3 as iio

    buf = io.BytesIO()
    iio.imwrite(buf, np.ascontiguousarray(image, np.uint8), extension=".png")
    return buf.getvalue()


def html_figure(images: Iterable[tuple[np.ndarray, str]], caption: str = "") -> str:
    """Images side by side, each with its label, and a caption under them: an HTML
    ``<figure>`` with the PNGs inline (what Jupyter shows for ``_repr_html_``).
    ``image-rendering: pixelated`` keeps single pixels sharp when a browser scales."""
    cells = []
    for image, label in images:
        data = base64.b64encode(png_bytes(image)).decode("ascii")
        h, w = image.shape[:2]
        cells.append(
            '<div style="display:inline-block;margin:0 6px 0 0;text-align:center">'
            f'<img src="data:image/png;base64,{data}" width="{w}" height="{h}" '
            'style="image-rendering:pixelated" alt="'
            + html.escape(label)
            + '"/>'
            + (f"<br/><small>{html.escape(label)}</small>" if label else "")
            + "</div>"
        )
    cap = f"<figcaption><small>{html.escape(caption)}</small></figcaption>"
    body = "".join(cells) + (cap if caption else "")
    return f"<figure style='margin:0'>{body}</figure>"


class RenderResult:
    """One rendered frame.

    image: uint8 [H, W, 3] after the gamma LUT; linear: float [H, W, 3] linear RGB in
    [0, 1]; gbuffer: a :class:`GBuffer`; backend: its name; timings: seconds per stage
    (``wall``: the whole render call, readback included, where the API timed it);
    mode: the shading mode it was rendered in (``flat``, ``gouraud``, ``phong``), or
    None where the caller did not say.

    A backend reads back only the outputs asked for. ``linear`` and ``gbuffer`` left
    out are fetched on first access by ``fetch`` (rendering the same scene again with
    every output, so only the code that uses them pays), or are None without one.

    In Jupyter a result shows itself: the image with a caption of backend, mode,
    frame time and size (``_repr_html_``; ``_repr_png_`` for other front ends).
    """

    __slots__ = (
        "image",
        "backend",
        "timings",
        "mode",
        "_linear",
        "_gbuffer",
        "_fetch",
    )

    def __init__(
        self,
        linear: np.ndarray | None,
        image: np.ndarray,
        gbuffer: GBuffer | None,
        backend: str,
        timings: dict | None = None,
        *,
        fetch: Callable[[], RenderResult] | None = None,
        mode: str | None = None,
    ):
        self.image = image
        self.backend = backend
        self.timings = {} if timings is None else timings
        self.mode = None if mode is None else str(mode)
        self._linear, self._gbuffer, self._fetch = linear, gbuffer, fetch

    def _complete(self) -> None:
        fetch, self._fetch = self._fetch, None
        full = fetch()
        if self._linear is None:
            self._linear = full.linear
        if self._gbuffer is None:
            self._gbuffer = full.gbuffer

    @property
    def linear(self) -> np.ndarray | None:
        if self._linear is None and self._fetch is not None:
            self._complete()
        return self._linear

    @property
    def gbuffer(self) -> GBuffer | None:
        if self._gbuffer is None and self._fetch is not None:
            self._complete()
        return self._gbuffer

    def loaded(self, name: str):
        """The output ``name`` if it was read back, else None (fetches nothing)."""
        return {"image": self.image, "linear": self._linear, "gbuffer": self._gbuffer}[
            name
        ]

    @property
    def frame_time(self) -> float | None:
        """Seconds the frame took: ``timings["wall"]`` (the render call as the API
        timed it), else the sum of the backend's stage times (``frame`` where the
        backend gives one), or None without timings."""
        t = self.timings
        if "wall" in t:
            return float(t["wall"])
        if "frame" in t:
            return float(t["frame"])
        stages = ("prepare", "upload", "gpu", "readback", "raster", "shade")
        found = [float(t[k]) for k in stages if k in t]
        return sum(found) if found else None

    def caption(self) -> str:
        """``compute · phong · 12.3 ms · 320x240``: what the notebook shows under the
        image (the parts that are known)."""
        h, w = self.image.shape[:2]
        parts = [self.backend]
        if self.mode:
            parts.append(self.mode)
        if self.frame_time is not None:
            parts.append(f"{1e3 * self.frame_time:.1f} ms")
        parts.append(f"{w}x{h}")
        return " \u00b7 ".join(parts)

    def _repr_png_(self) -> bytes:
        return png_bytes(self.image)

    def _repr_html_(self) -> str:
        return html_figure([(self.image, "")], self.caption())

    def __repr__(self) -> str:
        h, w = self.image.shape[:2]
        return f"RenderResult({self.backend}, {w}x{h})"


@dataclass(frozen=True)
class ScreenTriangles:
    """Triangles after clipping, snapping and orientation, ready for the raster stage.

    X, Y: int64 [T, 3] snapped window coordinates (1/256 px); z: float64 [T, 3] z_ndc;
    w: float64 [T, 3] clip w; face: int64 [T] original triangle index;
    bary: float64 [T, 3, 3] barycentrics of each vertex in the original triangle.
    Every triangle has positive signed area (degenerate ones are removed).
    """

    X: np.ndarray
    Y: np.ndarray
    z: np.ndarray
    w: np.ndarray
    face: np.ndarray
    bary: np.ndarray
