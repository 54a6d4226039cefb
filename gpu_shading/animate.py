"""Turntables: a scene rendered from N cameras around its target, optionally side by
side in several shading modes, written as a GIF or an MP4.

A moving highlight is where the lecture's shading modes part ways: Gouraud lights only
the vertices, so its highlight jumps from vertex to vertex and blinks out between
them, while Phong's slides smoothly over the surface (lecture 6.4).

>>> frames = turntable(scene, 24, backend="compute")            # doctest: +SKIP
>>> frames.shape                                                # doctest: +SKIP
(24, 240, 320, 3)
>>> side = turntable(scene, 24, modes=("flat", "gouraud", "phong"))  # doctest: +SKIP
>>> write_animation(side, "spin.gif", fps=12)                    # doctest: +SKIP

Every frame comes from ONE kept :class:`~gpu_shading.Renderer` (device, pipelines and
meshes made once; a change of camera recompiles nothing), so frame ``k`` is exactly
``Renderer(backend).render(turntable_scene(scene, k, n))``. The camera turns about the
camera's ``up`` axis through the target, the eye at its distance and height, by
``360 k / n`` degrees, so the last frame leads back into the first.

GIFs are written by imageio's pillow plugin (a palette of 256 colours per frame: the
frames come back from the file within a few levels, not bit for bit); MP4s by
imageio-ffmpeg (the ``[video]`` extra; H.264 in yuv420p, so an odd width or height is
padded by one pixel of the last column or row). The progress bar is tqdm's where it is
installed, else a counter on stderr.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np

from .api import AUTO, Renderer, effective_scene
from .errors import SceneError
from .scene import Scene
from .shading import SHADING_MODES

#: What ``write_animation`` can write, by file suffix.
ANIMATION_SUFFIXES = (".gif", ".mp4")


def orbit_eye(eye, target, up, angle_deg: float) -> np.ndarray:
    """``eye`` rotated by ``angle_deg`` about the axis ``up`` through ``target``
    (Rodrigues' rotation formula; positive angles turn counter-clockwise seen from
    above): float64 [3]."""
    e = np.asarray(eye, np.float64) - np.asarray(target, np.float64)
    k = np.asarray(up, np.float64)
    k = k / np.linalg.norm(k)
    t = np.radians(angle_deg)
    rotated = (
        e * np.cos(t) + np.cross(k, e) * np.sin(t) + k * np.dot(k, e) * (1 - np.cos(t))
    )
    return np.asarray(target, np.float64) + rotated


def _turned_light(light, target, up, angle_deg: float):
    """A light turned with the camera: positions about the axis through ``target``,
    directions about the axis alone."""
    changes = {}
    if hasattr(light, "position"):
        changes["position"] = tuple(
            float(v) for v in orbit_eye(light.position, target, up, angle_deg)
        )
    if hasattr(light, "direction"):
        changes["direction"] = tuple(
            float(v) for v in orbit_eye(light.direction, (0, 0, 0), up, angle_deg)
        )
    return dataclasses.replace(light, **changes) if changes else light


def turntable_scene(scene: Scene, k: int, n: int, turn_lights: bool = False) -> Scene:
    """The scene of frame ``k`` of ``n``: the camera turned by ``360 k / n`` degrees
    about its ``up`` axis through the target. ``turn_lights``: the lights turn with
    it, as if the objects turned on a turntable in front of a fixed camera and fixed
    lights (the lighting stays put on screen and slides over the objects)."""
    if n < 1:
        raise SceneError(f"turntable = {n}: must be >= 1 frames")
    cam = scene.camera
    angle = 360.0 * k / n
    eye = orbit_eye(cam.eye, cam.target, cam.up, angle)
    out = scene.with_camera(eye=tuple(float(v) for v in eye))
    if turn_lights:
        lights = tuple(
            _turned_light(li, cam.target, cam.up, angle) for li in out.lights
        )
        out = dataclasses.replace(out, lights=lights)
    return out


def parse_modes(text: str | Iterable[str] | None) -> tuple[str, ...] | None:
    """``"flat,gouraud,phong"`` (or an iterable of names) -> a tuple of shading
    modes, checked; None stays None (the scene's own mode)."""
    if text is None:
        return None
    names = text.split(",") if isinstance(text, str) else list(text)
    names = tuple(n.strip() for n in names if n.strip())
    bad = [n for n in names if n not in SHADING_MODES]
    if bad or not names:
        raise SceneError(
            f"compare = {','.join(names)!r}: expected shading modes from "
            f"{', '.join(SHADING_MODES)}, separated by commas"
        )
    return names


class Progress:
    """A progress bar over ``total`` steps: tqdm where it is installed (and
    ``enabled``), else ``frame k/N`` rewritten in place on ``stream``."""

    def __init__(self, total: int, desc: str = "frames", enabled: bool = True,
                 stream=None):  # fmt: skip
        self.total, self.count, self.desc = total, 0, desc
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._bar = None
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self._bar = tqdm(total=total, desc=desc, file=self.stream, leave=False)

    def update(self) -> None:
        self.count += 1
        if self._bar is not None:
            self._bar.update(1)
        elif self.enabled:
            end = "\n" if self.count == self.total else ""
            print(f"\r{self.desc} {self.count}/{self.total}", end=end, file=self.stream,
                  flush=True)  # fmt: skip

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def turntable(
    scene: Scene | str,
    n: int,
    *,
    backend: str = AUTO,
    modes: Sequence[str] | str | None = None,
    size: tuple[int, int] | None = None,
    renderer: Renderer | None = None,
    progress: bool | Callable[[int, int], None] = False,
    turn_lights: bool = False,
) -> np.ndarray:
    """``n`` frames around the target: ``uint8 [n, H, W * len(modes), 3]``.

    ``modes``: shading modes side by side, left to right (``"flat,gouraud,phong"`` or
    a sequence; default the scene's own mode alone). ``renderer``: the kept renderer
    to use (default a new ``Renderer(backend)``, kept for every frame and mode).
    ``progress``: True for a progress bar on stderr, or a callable ``(k, n)`` called
    after each frame. ``turn_lights``: see :func:`turntable_scene`.
    """
    scene = effective_scene(scene, size=size)
    modes = parse_modes(modes) or (str(scene.shading.mode),)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SceneError(f"turntable = {n!r}: must be a whole number of frames >= 1")
    renderer = renderer if renderer is not None else Renderer(backend)
    W, H = scene.output.width, scene.output.height
    frames = np.empty((n, H, W * len(modes), 3), np.uint8)
    bar = Progress(n, enabled=progress is True)
    try:
        for k in range(n):
            view = turntable_scene(scene, k, n, turn_lights)
            for j, mode in enumerate(modes):
                image = renderer.render(view, shading=mode).image
                frames[k, :, j * W : (j + 1) * W] = image[..., :3]
            bar.update()
            if callable(progress):
                progress(k + 1, n)
    finally:
        bar.close()
    return frames


def _even(frames: np.ndarray) -> np.ndarray:
    """Pad [N, H, W, 3] to even H and W by repeating the last row / column (H.264 in
    yuv420p needs both even)."""
    h, w = frames.shape[1:3]
    return np.pad(frames, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def check_animation_path(path: str | Path) -> Path:
    """``path`` if its suffix is one :func:`write_animation` writes, else a
    SceneError naming the choices."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise SceneError(
            f"-o {path}: an animation is {' or '.join(ANIMATION_SUFFIXES)}, "
            f"not {suffix!r}"
        )
    return path


def write_animation(frames: np.ndarray, path: str | Path, fps: float = 12) -> Path:
    """Write ``frames`` (uint8 [N, H, W, 3]) as a looping GIF or an MP4 (H.264,
    imageio-ffmpeg) by ``path``'s suffix; returns the path."""
    import imageio.v3 as iio

    path = check_animation_path(path)
    suffix = path.suffix.lower()
    frames = np.ascontiguousarray(frames, np.uint8)
    if fps <= 0:
        raise SceneError(f"fps = {fps}: must be > 0")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        # pillow's GIF writer takes the frame duration in milliseconds; loop=0 repeats.
        iio.imwrite(path, frames, extension=".gif", duration=1000.0 / fps, loop=0)
    elif suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise SceneError(
                f"-o {path}: MP4 needs imageio-ffmpeg (pip install "
                "'gpu-shading[video]'); or write a .gif"
            ) from None
        iio.imwrite(
            path,
            _even(frames),
            plugin="FFMPEG",
            fps=fps,
            codec="libx264",
            macro_block_size=1,  # we padded to even sizes: no resizing
            quality=8,
        )
    return path


def read_animation(path: str | Path) -> np.ndarray:
    """The frames of a GIF or MP4 written by :func:`write_animation`: uint8
    [N, H, W, 3]."""
    import imageio.v3 as iio

    path = Path(path)
    if path.suffix.lower() == ".mp4":
        frames = iio.imread(path, plugin="FFMPEG")
    else:
        frames = iio.imread(path, index=None)
    frames = np.asarray(frames)
    if frames.ndim == 3:
        frames = frames[None]
    return frames[..., :3]


def strip(frames: np.ndarray, count: int = 6) -> np.ndarray:
    """``count`` frames evenly spaced through the animation, side by side: the
    frame strip of the README (uint8 [H, count W, 3])."""
    idx = np.linspace(0, len(frames), count, endpoint=False).astype(int)
    return np.concatenate(list(frames[idx]), axis=1)


def render_turntable(
    scene: Scene | str,
    n: int,
    output: str | Path,
    *,
    fps: float = 12,
    **options,
) -> np.ndarray:
    """:func:`turntable` then :func:`write_animation`; returns the frames."""
    check_animation_path(output)  # before the frames are rendered, not after
    frames = turntable(scene, n, **options)
    write_animation(frames, output, fps=fps)
    return frames


__all__ = [
    "ANIMATION_SUFFIXES",
    "Progress",
    "check_animation_path",
    "orbit_eye",
    "parse_modes",
    "read_animation",
    "render_turntable",
    "strip",
    "turntable",
    "turntable_scene",
    "write_animation",
]
