"""The windowed viewer (gpu_shading/viewer.py).

Unit behaviour of ViewState / scene_for / the key, drag and wheel transitions; the
messages when no window can open; and a real window: Xvfb, the viewer as a subprocess,
key presses, drags, wheel clicks and resizes sent with xdotool, the window captured with
xwd (parsed here, no ImageMagick) and compared with the headless render of the state
the viewer reports. Under bare Xvfb there is no window manager, so the window's
contents are exactly the client area.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib.util
import os
import queue
import re
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from gpu_shading import render
from gpu_shading.scene.toml import load_scene
from gpu_shading.viewer import main
from gpu_shading.viewstate import (
    MAX_ELEVATION_DEG,
    ViewState,
    apply_drag,
    apply_key,
    apply_wheel,
    orbit_eye,
    scene_for,
)

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "demos" / "scenes" / "spheres.toml"
SIZE = (160, 120)

#: Max 8-bit difference, and why.
TOLERANCE = {
    # The window shows the headless uint8 image itself: rendercanvas uploads it to an
    # rgba8unorm texture of the window's size and samples texel centres (nearest) into
    # a non-sRGB surface, so nothing is converted or rounded on the way.
    "window_vs_headless": 0,
    # S writes the very image the window shows, losslessly (PNG).
    "screenshot_vs_headless": 0,
}
#: Resident memory may grow by at most this much over a second round of eight new
#: window sizes after a first round of eight. Measured: 1-5 MB (allocator noise). A
#: reference render at those sizes (~300x220) holds ~4.5 MB of images and G-buffer, so
#: a viewer that kept every size's render would add ~35 MB (tried: +38 MB).
RSS_GROWTH_LIMIT_MB = 16

X11_TOOLS = ("Xvfb", "xdotool", "xwd")
HAVE_VIEWER_EXTRA = all(
    importlib.util.find_spec(m) is not None for m in ("rendercanvas", "glfw")
)
needs_extra = pytest.mark.skipif(
    not HAVE_VIEWER_EXTRA,
    reason="the [viewer] extra is not installed: pip install -e '.[viewer]' "
    "(make test does it)",
)
needs_x11 = pytest.mark.skipif(
    any(shutil.which(t) is None for t in X11_TOOLS),
    reason=f"{', '.join(t for t in X11_TOOLS if shutil.which(t) is None)} not found: "
    "apt-get install xvfb xdotool x11-apps (make test does it as root, "
    "see scripts/ensure_x11.sh)",
)


@pytest.fixture(scope="module")
def base():
    return load_scene(SCENE)


# --------------------------------------------------------------------------- units


def test_initial_state_is_the_scene_file(base):
    state = ViewState.initial(base)
    assert state.size == (base.output.width, base.output.height)
    assert state.shading == base.shading.mode == "phong"
    assert scene_for(state, base) == base
    small = ViewState.initial(base, size=SIZE)
    expected = render(base, size=SIZE).image
    assert np.array_equal(render(scene_for(small, base)).image, expected)


def test_keys_change_one_thing_each(base):
    s0 = ViewState.initial(base, size=SIZE)
    assert apply_key(s0, "1", base).shading == "flat"
    assert apply_key(s0, "2", base).shading == "gouraud"
    assert apply_key(apply_key(s0, "1", base), "3", base).shading == "phong"
    assert apply_key(s0, "i", base).interpolation == "screen"
    assert apply_key(apply_key(s0, "I", base), "i", base).interpolation == (
        "perspective"
    )
    assert scene_for(apply_key(s0, "i", base), base).shading.interpolation == "screen"
    assert apply_key(s0, "x", base) == s0  # not a view key
    assert apply_key(s0, "c", base) == s0  # backends are the window's business


def test_b_sets_every_materials_model(base):
    s0 = ViewState.initial(base, size=SIZE)
    # The demo mixes both models: red is phong, blue is blinn.
    assert [o.material.model for o in base.objects] == ["phong", "blinn"]
    s1 = apply_key(s0, "b", base)
    assert [o.material.model for o in scene_for(s1, base).objects] == ["blinn"] * 2
    s2 = apply_key(s1, "B", base)
    assert [o.material.model for o in scene_for(s2, base).objects] == ["phong"] * 2
    assert apply_key(s2, "b", base).model == "blinn"


def test_plus_minus_scale_shininess(base):
    s0 = ViewState.initial(base, size=SIZE)
    n0 = [o.material.shininess for o in base.objects]
    up = apply_key(s0, "+", base)
    assert [o.material.shininess for o in scene_for(up, base).objects] == [
        n * 1.25 for n in n0
    ]
    down = apply_key(s0, "-", base)
    got = [o.material.shininess for o in scene_for(down, base).objects]
    assert got == pytest.approx([n * 0.8 for n in n0], rel=1e-15)
    # Steps are counted, not multiplied, so + then - is the scene again exactly.
    assert scene_for(apply_key(up, "-", base), base) == scene_for(s0, base)
    assert apply_key(s0, "=", base) == up  # '+' without shift on US layouts


def test_l_cycles_all_then_each_light(base):
    s = ViewState.initial(base, size=SIZE)
    seen = []
    for _ in range(len(base.lights) + 1):
        s = apply_key(s, "l", base)
        seen.append(s.light)
        lights = scene_for(s, base).lights
        assert lights == (base.lights if s.light is None else (base.lights[s.light],))
    assert seen == [0, 1, 2, None]
    with pytest.raises(ValueError, match="has 3 light"):
        scene_for(dataclasses.replace(s, light=3), base)


def test_orbit_keeps_the_target_and_distance(base):
    cam = base.camera
    d = np.linalg.norm(np.subtract(cam.eye, cam.target))
    assert orbit_eye(cam, 0.0, 0.0, 1.0) == pytest.approx(cam.eye, abs=1e-12)
    assert orbit_eye(cam, 360.0, 0.0, 1.0) == pytest.approx(cam.eye, abs=1e-12)
    # eye (0, 0.6, 6), up +y: a quarter turn of azimuth moves the eye to +x.
    eye = orbit_eye(cam, 90.0, 0.0, 1.0)
    assert eye == pytest.approx((6.0, 0.6, 0.0), abs=1e-12)
    for yaw, pitch in [(30.0, 20.0), (-100.0, -50.0)]:
        e = orbit_eye(cam, yaw, pitch, 1.0)
        assert np.linalg.norm(np.subtract(e, cam.target)) == pytest.approx(d)
    e = orbit_eye(cam, 10.0, 10.0, 0.5)
    assert np.linalg.norm(np.subtract(e, cam.target)) == pytest.approx(d / 2)


def test_drag_and_wheel(base):
    s0 = ViewState.initial(base, size=SIZE)
    right = apply_drag(s0, 20.0, 0.0, base)
    # Dragging right turns the scene right: the eye moves towards -x.
    assert scene_for(right, base).camera.eye[0] < 0
    far_down = apply_drag(s0, 0.0, 10_000.0, base)
    eye = np.subtract(scene_for(far_down, base).camera.eye, base.camera.target)
    elevation = np.degrees(np.arcsin(eye[1] / np.linalg.norm(eye)))
    assert elevation == pytest.approx(MAX_ELEVATION_DEG)
    # Back up by less than was dragged past the pole: the clamp did not accumulate.
    assert apply_drag(far_down, 0.0, -20.0, base).pitch_deg < far_down.pitch_deg
    closer = apply_wheel(s0, -100.0)  # one notch away from the user
    assert closer.zoom == pytest.approx(1 / 1.1)
    assert apply_wheel(closer, 100.0).zoom == pytest.approx(1.0)
    assert apply_wheel(s0, -1e6).zoom == pytest.approx(0.05)


def test_view_state_rejects_bad_values():
    with pytest.raises(ValueError, match="shading = 'toon'"):
        ViewState(size=SIZE, shading="toon")
    with pytest.raises(ValueError, match="size"):
        ViewState(size=(0, 10))
    with pytest.raises(ValueError, match="backend"):
        ViewState(size=SIZE, backend="vulkan")
    with pytest.raises(ValueError, match="model"):
        ViewState(size=SIZE, model="cook-torrance")


# --------------------------------------------------------------------------- no window


def test_missing_extra_names_the_install_command(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rendercanvas.glfw", None)  # import fails
    assert main([str(SCENE)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'gpu-shading[viewer]'" in err


@needs_extra
@pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="DISPLAY decides only on Linux"
)
def test_no_display_says_how_to_render_headless(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main([str(SCENE)]) == 2
    err = capsys.readouterr().err
    assert "no display available" in err
    assert f"gpu-shading render {SCENE} -o out.png" in err


@needs_extra
def test_unreachable_display_is_one_message_no_traceback():
    env = dict(os.environ, DISPLAY=":987")  # nothing listens there
    env.pop("WAYLAND_DISPLAY", None)
    proc = subprocess.run(
        [sys.executable, "-m", "gpu_shading.cli", "view", str(SCENE)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "no display available" in proc.stderr and ":987" in proc.stderr
    assert "gpu-shading render" in proc.stderr
    assert "Traceback" not in proc.stderr


# --------------------------------------------------------------------------- window


def parse_xwd(data: bytes) -> np.ndarray:
    """An X Window Dump (xwd, format version 7, ZPixmap, 32 bits per pixel) as
    uint8 [H, W, 3] RGB, using the file's own channel masks and byte order."""
    header = np.frombuffer(data[:100], ">u4").astype(np.int64)
    header_size, version, pixmap_format = header[0], header[1], header[2]
    width, height = header[4], header[5]
    byte_order, bits_per_pixel, bytes_per_line = header[7], header[11], header[12]
    masks, ncolors = header[14:17], header[19]
    if (version, pixmap_format, bits_per_pixel) != (7, 2, 32):
        raise ValueError(
            f"xwd: version {version}, format {pixmap_format}, {bits_per_pixel} bpp: "
            "only version 7 ZPixmap at 32 bpp is read here"
        )
    offset = int(header_size + 12 * ncolors)  # XWDColor entries are 12 bytes
    words = np.frombuffer(
        data,
        "<u4" if byte_order == 0 else ">u4",  # 0 = LSBFirst
        count=int(height * bytes_per_line // 4),
        offset=offset,
    ).reshape(int(height), int(bytes_per_line // 4))[:, : int(width)]
    rgb = np.empty((int(height), int(width), 3), np.uint8)
    for c, mask in enumerate(int(m) for m in masks):
        shift = (mask & -mask).bit_length() - 1
        rgb[..., c] = (words & mask) >> shift
    return rgb


class Xvfb:
    """A virtual X server on a free display number (Xvfb picks it: -displayfd)."""

    def __init__(self, log: Path):
        r, w = os.pipe()
        self.log = open(log, "wb")
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", "800x600x24"]
            + ["-nolisten", "tcp"],
            pass_fds=(w,),
            stdout=self.log,
            stderr=self.log,
        )
        os.close(w)
        number = b""
        deadline = time.monotonic() + 20
        while not number.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([r], [], [], left)[0]:
                self.close()
                raise RuntimeError(f"Xvfb did not start, see {log}")
            chunk = os.read(r, 16)
            if not chunk:
                self.close()
                raise RuntimeError(f"Xvfb exited, see {log}")
            number += chunk
        os.close(r)
        self.display = f":{int(number)}"

    def close(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


class ViewerProcess:
    """``gpu-shading view`` in a subprocess, its stdout read line by line."""

    def __init__(self, display: str, workdir: Path, args: list[str]):
        self.env = dict(
            os.environ,
            DISPLAY=display,
            GPU_SHADING_ADAPTER="cpu",
            # Without it Mesa's WSI prints "XDG_RUNTIME_DIR is invalid" on stderr.
            XDG_RUNTIME_DIR=str(workdir),
        )
        self.env.pop("WAYLAND_DISPLAY", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "gpu_shading.cli", "view", *args],
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        threading.Thread(target=self._pump, args=(self.proc.stdout, True)).start()
        threading.Thread(target=self._pump, args=(self.proc.stderr, False)).start()

    def _pump(self, stream, is_stdout):
        for line in stream:
            (self.stdout if is_stdout else self.stderr).append(line)
            if is_stdout:
                self.lines.put(line)

    def wait_line(self, pattern: str, timeout: float = 15.0) -> re.Match:
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self.lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise AssertionError(
                    f"viewer printed no line matching {pattern!r} in {timeout} s; "
                    f"stdout: {''.join(self.stdout)[-2000:]!r} "
                    f"stderr: {''.join(self.stderr)[-2000:]!r}"
                ) from None
            m = re.search(pattern, line)
            if m:
                return m

    def x(self, *args: str, check: bool = True) -> str:
        out = subprocess.run(
            list(args), env=self.env, capture_output=True, timeout=20, check=check
        )
        return out.stdout.decode()

    def rss_mb(self) -> float:
        status = Path(f"/proc/{self.proc.pid}/status").read_text()
        return int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1)) / 1024


def state_from_frame_line(m: re.Match) -> ViewState:
    """Rebuild the ViewState from the viewer's ``frame N: WxH key=repr ...`` line."""
    w, h, fields = int(m.group(1)), int(m.group(2)), m.group(3)
    values = {k: ast.literal_eval(v) for k, v in re.findall(r"(\w+)=(\S+)", fields)}
    return ViewState(size=(w, h), **values)


FRAME = r"^frame \d+: (\d+)x(\d+) (.*) \([\d.]+ ms\)$"


def frame_where(**expect) -> str:
    """A FRAME pattern that also requires ``key=repr(value)`` for each expectation."""
    looks = "".join(
        rf"(?=.*\b{k}={re.escape(repr(v))}(?:\s|$))" for k, v in expect.items()
    )
    return r"^(?=frame)" + looks + FRAME[1:]


def write_failure(folder: Path, name: str, got: np.ndarray, want: np.ndarray) -> Path:
    out = folder / f"viewer-{name}"
    out.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out / "window.png", got)
    iio.imwrite(out / "headless.png", want)
    if got.shape == want.shape:
        diff = np.abs(got.astype(np.int16) - want).max(axis=2)
        magnified = np.clip(diff * 32, 0, 255).astype(np.uint8)
        iio.imwrite(out / "diff_x32.png", np.kron(magnified, np.ones((4, 4), np.uint8)))
    return out


@needs_extra
@needs_x11
def test_window_shows_the_headless_render(base, tmp_path):
    t_start = time.monotonic()
    xvfb = Xvfb(tmp_path / "xvfb.log")
    shots = tmp_path / "shots"
    viewer = None
    try:
        viewer = ViewerProcess(
            xvfb.display,
            tmp_path,
            [str(SCENE), "--backend", "reference", "--size", "160x120", "-v"]
            + ["--screenshot-dir", str(shots)],
        )
        wid = viewer.x("xdotool", "search", "--sync", "--name", "gpu-shading view")
        wid = wid.split()[0]

        def capture() -> np.ndarray:
            xwd = subprocess.run(
                ["xwd", "-id", wid, "-silent"],
                env=viewer.env,
                capture_output=True,
                timeout=20,
                check=True,
            )
            return parse_xwd(xwd.stdout)

        def expect_window(state: ViewState, name: str) -> np.ndarray:
            """Poll the window until it shows render(scene_for(state)) (the frame is
            presented shortly after the viewer reports it); fail with images."""
            want = render(scene_for(state, base), backend=state.backend).image
            tol = TOLERANCE["window_vs_headless"]
            deadline = time.monotonic() + 10
            while True:
                got = capture()
                if got.shape == want.shape:
                    err = int(np.abs(got.astype(np.int16) - want).max())
                    if err <= tol:
                        return want
                if time.monotonic() > deadline:
                    folder = write_failure(tmp_path, name, got, want)
                    raise AssertionError(
                        f"{name}: the window ({got.shape}) does not show the headless "
                        f"render of {state} ({want.shape}) within {tol}; see {folder}"
                    )
                time.sleep(0.05)

        def press(key: str, **expect) -> ViewState:
            viewer.x("xdotool", "key", "--window", wid, key)
            return state_from_frame_line(viewer.wait_line(frame_where(**expect)))

        state = ViewState.initial(base, backend="reference", size=SIZE)
        assert state_from_frame_line(viewer.wait_line(FRAME)) == state
        expect_window(state, "initial")

        # Each key: the viewer's new state is the pure transition of the old one,
        # and the window shows that state's headless render.
        flat = apply_key(state, "1", base)
        assert press("1", shading="flat") == flat
        flat_img = expect_window(flat, "flat")
        gouraud = apply_key(flat, "2", base)
        assert press("2", shading="gouraud") == gouraud
        gouraud_img = expect_window(gouraud, "gouraud")
        title = viewer.x("xdotool", "getwindowname", wid)
        assert "gouraud" in title and "reference" in title, title
        assert re.search(r"\d+\.\d ms", title), title
        # The two modes differ visibly here, so the comparisons above can fail.
        assert np.abs(flat_img.astype(np.int16) - gouraud_img).max() > 8
        state = apply_key(gouraud, "b", base)
        assert press("b", model="blinn") == state
        state = apply_key(state, "+", base)
        assert press("plus", shininess_steps=1) == state
        state = apply_key(state, "l", base)
        assert press("l", light=0) == state
        state = apply_key(state, "l", base)
        assert press("l", light=1) == state
        expect_window(state, "blinn-shinier-light1")

        # C: the next backend that works, or a message that there is none.
        viewer.x("xdotool", "key", "--window", wid, "c")
        m = viewer.wait_line(r"^backend: (\w+)")
        state = dataclasses.replace(state, backend=m.group(1))
        if state.backend == "reference":
            assert "not installed" in m.string or "failed" in m.string
        expect_window(state, f"backend-{state.backend}")

        viewer.x("xdotool", "key", "--window", wid, "h")
        viewer.wait_line(r"^keys:$")
        assert viewer.wait_line(r"^\s+S\s+save a screenshot")

        # S writes the headless image of this state and says where.
        viewer.x("xdotool", "key", "--window", wid, "s")
        path = Path(viewer.wait_line(r"^screenshot: (.+\.png)$").group(1))
        shot = iio.imread(path)
        want = render(scene_for(state, base), backend=state.backend).image
        err = int(np.abs(shot.astype(np.int16) - want).max())
        assert err <= TOLERANCE["screenshot_vs_headless"]
        assert path.parent == shots.resolve()

        # Drag to orbit and click the wheel to zoom: the window shows the state the
        # viewer reports, which has moved away from the scene's eye.
        viewer.x("xdotool", "mousemove", "--window", wid, "40", "60")
        time.sleep(0.1)  # let glfw see the pointer enter before the press
        viewer.x("xdotool", "mousedown", "1")
        for x in range(50, 121, 10):
            viewer.x("xdotool", "mousemove", "--window", wid, str(x), "70")
            time.sleep(0.02)
        viewer.x("xdotool", "mouseup", "1")
        viewer.x("xdotool", "click", "4")  # wheel away from the user: zoom in
        moved = state_from_frame_line(viewer.wait_line(FRAME))
        while moved.zoom == 1.0:  # drag frames first, the wheel's frame last
            moved = state_from_frame_line(viewer.wait_line(FRAME))
        assert moved.yaw_deg != 0.0 and moved.zoom < 1.0
        expect_window(moved, "orbit-zoom")
        state = moved

        # Resizes: every new size renders at that size, and memory stays flat.
        def resize_round(sizes):
            for w, h in sizes:
                viewer.x("xdotool", "windowsize", wid, str(w), str(h))
                viewer.wait_line(rf"^frame \d+: {w}x{h} ")
            return viewer.rss_mb()

        round_a = [(200 + 24 * i, 150 + 18 * i) for i in range(8)]
        round_b = [(210 + 24 * i, 158 + 18 * i) for i in range(8)]
        rss_a = resize_round(round_a)
        rss_b = resize_round(round_b)
        assert rss_b - rss_a < RSS_GROWTH_LIMIT_MB, (rss_a, rss_b)
        expect_window(dataclasses.replace(state, size=round_b[-1]), "resized")

        # Escape closes the window and the process exits cleanly.
        # (xdotool may report BadWindow: the window is gone before the key release.)
        viewer.x("xdotool", "key", "--window", wid, "Escape", check=False)
        assert viewer.proc.wait(timeout=15) == 0
        assert "Traceback" not in "".join(viewer.stderr), viewer.stderr
    finally:
        if viewer is not None and viewer.proc.poll() is None:
            viewer.proc.kill()
            viewer.proc.wait()
        xvfb.close()
    assert time.monotonic() - t_start < 60
