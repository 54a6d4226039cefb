"""Heap corruption in lavapipe when one on-disk shader cache serves two vector widths.

    python scripts/repro_llvmpipe_128.py        # the three steps below, ~25 s
    python scripts/repro_llvmpipe_128.py --child  # one process: draw, print a sum

Standalone: wgpu-py and numpy only, inline WGSL, no gpu_shading import. It needs
Mesa's lavapipe (the adapter it asks for is the fallback/CPU one).

What it does: an indexed draw of an icosahedron (12 vertices, 20 triangles) with one
varying, 20 frames, in child processes that share a fresh, private Mesa shader cache
(``MESA_SHADER_CACHE_DIR``):

1. ``LP_NATIVE_VECTOR_WIDTH=256``: llvmpipe JIT-compiles the shaders for 8-wide
   vectors and stores the machine code in the cache. Exit 0.
2. ``LP_NATIVE_VECTOR_WIDTH=128``, same cache, 8 tries: the cache key does not
   hold the vector width, so llvmpipe loads the 8-wide code into a driver that sizes
   its buffers for 4-wide vectors. What you see: exit -6 (``malloc(): invalid next
   size (unsorted)``, ``corrupted size vs. prev_size``) or -11 (segmentation fault),
   in about half of the tries (so nearly always in one of 8), at the first malloc
   after the draws or when a thread exits.
3. ``LP_NATIVE_VECTOR_WIDTH=128`` with its own fresh cache: compiled for 4-wide,
   exit 0 every time. Then 256 bits on that cache: exit 0 here too, although it runs
   the cached 4-wide code (the same key mix-up the other way round; it happens not
   to write out of bounds).

The script exits 1 when step 2 crashed (the bug is present), 0 when it did not.

Upstream component: Mesa llvmpipe (the JIT under lavapipe), its on-disk shader cache.
Mesa's lp_disk_cache_create hashes the driver build, the gallivm perf flags and the CPU
caps into the cache id, and a shader's key is its variant key plus its NIR: nothing
there changes with ``LP_NATIVE_VECTOR_WIDTH`` (step 2 writes no new cache file). Seen
with Mesa 22.3.6 (Debian 12 ``mesa-vulkan-drivers`` 22.3.6-1+deb12u2), LLVM 15.0.6,
wgpu-py 0.32.0 (wgpu-native), on a 2-core AMD EPYC with AVX2 (default 256 bits). No
upstream report of it was found. A CPU without AVX2 (or ARM64) compiles for 128 bits
by default under a cache id of its own CPU caps, so it should not meet this unless
the width is forced there too; what crashes is forcing a width on a machine whose
cache holds code of the other width.

Not needed to trigger it: primitive_index, depth, culling, uniforms. Needed: an
indexed draw (the same triangles de-indexed did not crash) and a varying; it depends
on the vertex count and size (42 vertices with one attribute: no crash in 8 tries,
with four attributes: crashes). Pinning the process to one core (``taskset -c 0``)
hides it: the run writes new cache files (the CPU count is in the cache id), so
llvmpipe compiles afresh.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

WGSL = """
struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>) -> Varyings {
    // A perspective camera 4.5 units from the origin, looking down -z.
    let w = 4.5 - p.z;
    let clip = vec4<f32>(3.5 * p.x, 3.5 * p.y, 1.001 * w - 0.1001, w);
    return Varyings(clip, p);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    return vec4<f32>(0.5 + 0.5 * in.normal, 1.0);
}
"""

FRAMES = 20
TRIES = 8  # each crashes with probability ~1/2
SIZE = 256


def icosahedron():
    """positions: float32 [12, 3] (unit length); triangles: uint32 [20, 3]."""
    import numpy as np

    t = (1.0 + 5.0**0.5) / 2.0
    p = np.array(
        [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
         (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)],
        np.float64,
    )  # fmt: skip
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    f = np.array(
        [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
         (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
         (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
         (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)],
        np.uint32,
    )  # fmt: skip
    return p.astype(np.float32), f


def child() -> int:
    """Draw FRAMES frames; print the adapter and the image sum of the last one."""
    import numpy as np
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(force_fallback_adapter=True)
    print(adapter.info["device"], flush=True)
    device = adapter.request_device_sync()
    module = device.create_shader_module(code=WGSL)
    pipeline = device.create_render_pipeline(
        layout="auto",
        vertex={
            "module": module,
            "entry_point": "vs",
            "buffers": [
                {
                    "array_stride": 12,
                    "attributes": [
                        {"format": "float32x3", "offset": 0, "shader_location": 0}
                    ],
                }
            ],
        },
        primitive={"topology": "triangle-list"},
        fragment={
            "module": module,
            "entry_point": "fs",
            "targets": [{"format": "rgba32float"}],
        },
    )
    positions, triangles = icosahedron()
    usage = wgpu.BufferUsage
    vertices = device.create_buffer_with_data(data=positions, usage=usage.VERTEX)
    indices = device.create_buffer_with_data(data=triangles, usage=usage.INDEX)
    target = device.create_texture(
        size=(SIZE, SIZE, 1),
        format="rgba32float",
        usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC,
    )
    for _ in range(FRAMES):
        encoder = device.create_command_encoder()
        rpass = encoder.begin_render_pass(
            color_attachments=[
                {
                    "view": target.create_view(),
                    "clear_value": (0, 0, 0, 0),
                    "load_op": "clear",
                    "store_op": "store",
                }
            ]
        )
        rpass.set_pipeline(pipeline)
        rpass.set_vertex_buffer(0, vertices)
        rpass.set_index_buffer(indices, "uint32")
        rpass.draw_indexed(triangles.size)
        rpass.end()
        device.queue.submit([encoder.finish()])
        image = device.queue.read_texture(
            {"texture": target}, {"bytes_per_row": SIZE * 16}, (SIZE, SIZE, 1)
        )
    print("image sum", float(np.frombuffer(image, np.float32).sum()), flush=True)
    return 0


def run(width: int, cache: str) -> int:
    env = dict(os.environ, LP_NATIVE_VECTOR_WIDTH=str(width))
    env["MESA_SHADER_CACHE_DIR"] = cache
    env.pop("MESA_SHADER_CACHE_DISABLE", None)
    p = subprocess.run(
        [sys.executable, __file__, "--child"], env=env, capture_output=True, text=True
    )
    lines = [s for s in (p.stdout + p.stderr).splitlines() if "XDG_RUNTIME" not in s]
    files = sum(len(f) for _, _, f in os.walk(cache))
    print(
        f"  {width} bits: exit {p.returncode}, {files} cache files;", " | ".join(lines)
    )
    return p.returncode


def main() -> int:
    with tempfile.TemporaryDirectory() as shared:
        print("1. fresh cache, filled at 256 bits")
        run(256, shared)
        print("2. the same cache at 128 bits")
        crashed = [rc for rc in (run(128, shared) for _ in range(TRIES)) if rc != 0]
    with tempfile.TemporaryDirectory() as own:
        print("3. a fresh cache of its own at 128 bits, then 256 bits on it")
        clean = [run(128, own) for _ in range(3)] + [run(256, own)]
    print(
        f"step 2: {len(crashed)} of {TRIES} runs crashed; step 3: "
        f"{sum(rc != 0 for rc in clean)} of {len(clean)} failed"
    )
    if crashed:
        print("bug reproduced: llvmpipe ran cached 256-bit code at 128 bits")
    return 1 if crashed else 0


if __name__ == "__main__":
    sys.exit(child() if "--child" in sys.argv[1:] else main())
