"""Peer renderers for the study's frame-time ratios: pygfx (the same wgpu stack) and
PyVista/VTK (OpenGL; on a machine without a GPU, Mesa's llvmpipe through EGL or
OSMesa), each drawing the same triangles at the same size with its own Phong material.

Only time is compared, not pixels: the peers have their own light models (pygfx's is
physically based, VTK's is its own Phong), so their images are not the oracle's.

Every peer runs in a child process
(``python -m benchmarks.peers NAME MESH.npz``): a peer that is missing, fails
to create a context or crashes (a VTK segfault) costs the study one record with the
reason, not the run. The child writes one JSON line: ``{"ok": true, "frames_s": [...],
"median_s": ..., "first_frame_s": ..., ...}`` or ``{"ok": false, "reason": "..."}``.

The scene handed over (:func:`write_scene`) is an ``.npz`` with ``positions`` float32
[N, 3] (world space), ``normals`` float32 [N, 3], ``faces`` uint32 [M, 3] and the
camera, one point light, one directional light, the ambient intensity and the material.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gpu_shading.scene import AmbientLight, DirectionalLight, PointLight, Scene

from . import ROOT

#: Peer name -> the module it needs.
PEERS = {"pygfx": "pygfx", "pyvista": "pyvista"}


def missing(peer: str) -> str | None:
    """Why ``peer`` cannot run here (a sentence), or None when its package imports."""
    if peer not in PEERS:
        raise ValueError(f"peer = {peer!r}: must be one of {', '.join(PEERS)}")
    if importlib.util.find_spec(PEERS[peer]) is None:
        return (
            f"{peer} is not installed (pip install -e '.[bench]' installs it); "
            "the ratio against it is not measured"
        )
    return None


def version(peer: str) -> str | None:
    try:
        return importlib.metadata.version(PEERS[peer])
    except importlib.metadata.PackageNotFoundError:
        return None


def write_scene(path: Path, scene: Scene, draw) -> Path:
    """Save what a peer needs of ``scene`` (one object; the first point and
    directional light) and its prepared ``draw`` (:class:`~gpu_shading.mesh.DrawData`)
    as ``path`` (.npz)."""
    if len(scene.objects) != 1:
        raise ValueError(f"scene has {len(scene.objects)} objects: peers take one")
    point = next(x for x in scene.lights if isinstance(x, PointLight))
    directional = next(x for x in scene.lights if isinstance(x, DirectionalLight))
    ambient = sum(
        (np.asarray(x.intensity) for x in scene.lights if isinstance(x, AmbientLight)),
        np.zeros(3),
    )
    m = scene.objects[0].material
    cam = scene.camera
    np.savez(
        path,
        positions=np.asarray(draw.positions, np.float32),
        normals=np.asarray(draw.normals, np.float32),
        faces=np.asarray(draw.faces, np.uint32),
        size=np.array([scene.output.width, scene.output.height]),
        eye=np.array(cam.eye),
        target=np.array(cam.target),
        up=np.array(cam.up),
        fov_deg=np.array(cam.fov_deg),
        near_far=np.array([cam.near, cam.far]),
        point_position=np.array(point.position),
        point_intensity=np.array(point.intensity),
        directional=np.array(directional.direction),
        directional_intensity=np.array(directional.intensity),
        ambient=ambient,
        ka=np.array(m.ka),
        kd=np.array(m.kd),
        ks=np.array(m.ks),
        shininess=np.array(m.shininess),
        background=np.array(scene.output.background),
    )
    return path


def run_peer(
    peer: str,
    scene_file: Path,
    frames: int = 10,
    warmup: int = 2,
    timeout_s: float = 300.0,
    adapter: str | None = None,
) -> dict:
    """Time ``peer`` on ``scene_file`` (:func:`write_scene`) in a child process.

    Returns the child's record (``ok``, ``median_s``, ``frames_s``, ...) with
    ``peer`` and ``version``; ``ok`` False with a ``reason`` when the peer is
    missing, fails, crashes or runs past ``timeout_s``. ``adapter``: the
    ``GPU_SHADING_ADAPTER`` choice pygfx should follow (default: this process's).
    """
    base = {"peer": peer, "version": version(peer)}
    why = missing(peer)
    if why is not None:
        return base | {"ok": False, "reason": why}
    cmd = [sys.executable, "-m", "benchmarks.peers", peer, str(scene_file)]
    cmd += ["--frames", str(frames), "--warmup", str(warmup)]
    if adapter:
        cmd += ["--adapter", adapter]
    try:
        # From the repository's root, where ``-m benchmarks.peers`` is found.
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout_s, cwd=ROOT
        )
    except subprocess.TimeoutExpired:
        return base | {"ok": False, "reason": f"ran past {timeout_s:.0f} s"}
    record = None
    for line in reversed(proc.stdout.splitlines()):
        if line.startswith("{"):
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            break
    if record is None:
        tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
        return base | {
            "ok": False,
            "reason": f"{peer} exited with status {proc.returncode} "
            f"without a result: {tail or 'no output'}",
        }
    return base | record


# ----------------------------------------------------------------- the child side


def _timed(draw, frames: int, warmup: int) -> dict:
    """The first frame (contexts and pipelines made) timed apart, then ``warmup - 1``
    more untimed and ``frames`` timed (:func:`.timing.time_frames`)."""
    from .timing import time_frames

    last = [None]

    def frame():
        last[0] = draw()

    t0 = time.perf_counter()
    frame()
    first = time.perf_counter() - t0
    times = time_frames(frame, frames, max(0, warmup - 1)).tolist()
    img = np.asarray(last[0])
    return {
        "ok": True,
        "first_frame_s": first,
        "frames_s": times,
        "median_s": float(np.median(times)),
        "image_shape": list(img.shape),
        # A drawn object, not an empty frame: the share of pixels off the background.
        "covered_fraction": float(np.mean(np.any(img[..., :3] != img[0, 0, :3], -1))),
    }


def _pygfx(d, frames: int, warmup: int, adapter: str | None) -> dict:
    import os

    import pygfx as gfx
    from rendercanvas.offscreen import RenderCanvas

    from gpu_shading.gpu.device import _enumerate, _pick, adapter_choice

    if adapter:
        os.environ["GPU_SHADING_ADAPTER"] = adapter
    # The adapter the project's own backends use (gpu.device picks it in one place).
    chosen = _pick(_enumerate(), adapter_choice())
    gfx.renderers.wgpu.select_adapter(chosen)
    W, H = (int(v) for v in d["size"])
    canvas = RenderCanvas(size=(W, H), pixel_ratio=1)
    # pixel_ratio 1: the same pixel count as ours (pygfx would otherwise render at
    # the canvas's ratio and filter down).
    renderer = gfx.WgpuRenderer(canvas, pixel_ratio=1)
    scene = gfx.Scene()
    scene.add(gfx.Background.from_color(tuple(d["background"]) + (1.0,)))
    geometry = gfx.Geometry(
        positions=d["positions"], normals=d["normals"], indices=d["faces"]
    )
    material = gfx.MeshPhongMaterial(
        color=tuple(d["kd"]) + (1.0,),
        specular=tuple(d["ks"]) + (1.0,),
        shininess=float(d["shininess"]),
    )
    scene.add(gfx.Mesh(geometry, material))
    scene.add(gfx.AmbientLight(intensity=float(np.mean(d["ambient"]))))
    pl = gfx.PointLight(intensity=float(np.mean(d["point_intensity"])), decay=0)
    pl.local.position = tuple(d["point_position"])
    scene.add(pl)
    dl = gfx.DirectionalLight(intensity=float(np.mean(d["directional_intensity"])))
    dl.local.position = tuple(np.asarray(d["target"]) + d["directional"])
    scene.add(dl)
    near, far = (float(v) for v in d["near_far"])
    cam = gfx.PerspectiveCamera(float(d["fov_deg"]), W / H, depth_range=(near, far))
    cam.local.position = tuple(d["eye"])
    cam.world.reference_up = tuple(d["up"])
    cam.look_at(tuple(d["target"]))
    canvas.request_draw(lambda: renderer.render(scene, cam))
    out = _timed(canvas.draw, frames, warmup)
    out["adapter"] = chosen.summary
    return out


def _pyvista(d, frames: int, warmup: int) -> dict:
    import pyvista as pv

    W, H = (int(v) for v in d["size"])
    faces = np.hstack(
        [np.full((len(d["faces"]), 1), 3, np.int64), d["faces"].astype(np.int64)]
    ).ravel()
    mesh = pv.PolyData(d["positions"].astype(np.float64), faces)
    mesh.point_data["Normals"] = d["normals"]
    mesh.point_data.active_normals_name = "Normals"
    # lighting="none": only the lights below (no light kit).
    pl = pv.Plotter(off_screen=True, window_size=[W, H], lighting="none")
    # No MSAA (VTK's default is 8 samples): one sample per pixel, like ours.
    pl.disable_anti_aliasing()
    pl.set_background(tuple(d["background"]))
    ka = float(np.mean(d["ka"]))
    pl.add_mesh(
        mesh,
        color=tuple(d["kd"]),
        ambient=ka,
        diffuse=1.0,
        specular=float(np.mean(d["ks"])),
        specular_power=float(d["shininess"]),
        interpolation="phong",
        smooth_shading=True,
    )
    pl.add_light(
        pv.Light(
            position=tuple(d["point_position"]),
            focal_point=tuple(d["target"]),
            color=tuple(d["point_intensity"]),
            positional=True,
            cone_angle=90,
            light_type="scene light",
        )
    )
    pl.add_light(
        pv.Light(
            position=tuple(np.asarray(d["target"]) + d["directional"]),
            focal_point=tuple(d["target"]),
            color=tuple(d["directional_intensity"]),
            light_type="scene light",
        )
    )
    pl.camera.position = tuple(d["eye"])
    pl.camera.focal_point = tuple(d["target"])
    pl.camera.up = tuple(d["up"])
    pl.camera.view_angle = float(d["fov_deg"])
    pl.camera.clipping_range = tuple(float(v) for v in d["near_far"])
    pl.show(auto_close=False)

    def draw():
        pl.render()
        return pl.image  # glReadPixels of the colour buffer

    out = _timed(draw, frames, warmup)
    info = pl.render_window.ReportCapabilities().splitlines()
    out["context"] = "; ".join(
        line.strip() for line in info if "renderer" in line.lower()
    )[:200]
    pl.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks.peers", description="time one peer renderer"
    )
    p.add_argument("peer", choices=list(PEERS))
    p.add_argument("scene", help=".npz written by benchmarks.peers.write_scene")
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--adapter", help="GPU_SHADING_ADAPTER for pygfx")
    args = p.parse_args(argv)
    d = dict(np.load(args.scene))
    try:
        if args.peer == "pygfx":
            out = _pygfx(d, args.frames, args.warmup, args.adapter)
        else:
            out = _pyvista(d, args.frames, args.warmup)
    except Exception as exc:  # report any failure of the peer as the reason
        out = {"ok": False, "reason": f"{type(exc).__name__}: {exc}"}
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
