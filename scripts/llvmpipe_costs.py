"""What llvmpipe charges for each kind of memory operation in a compute shader.

    python scripts/llvmpipe_costs.py            # every kernel, 256-bit vectors
    LP_NATIVE_VECTOR_WIDTH=128 python scripts/llvmpipe_costs.py
    python scripts/llvmpipe_costs.py --only vec4,scalar4 --runs 15

Each kernel runs N invocations (64 a workgroup) that do one kind of memory operation
on index i (or on a shuffled index, ``rand``) and add the result into a register; one
store per invocation at the end keeps the compiler from dropping the loads. The
figure is the best wall time of ``--runs`` dispatches (submit to done; the machine may
be shared, the minimum is the least disturbed run) in nanoseconds per invocation,
with the empty kernel's time subtracted. Kernels are timed round-robin, so load on
the machine moves them alike.

What it showed (docs/performance.md, "What llvmpipe charges, operation by operation"):
Mesa 22.3's llvmpipe turns each storage-buffer load, store or atomic *instruction*
into a loop over the SIMD group's lanes (not a gather), whatever the number of
components it loads: one ``vec4<f32>`` costs about what one ``f32`` does, four
``f32`` four times as much; workgroup memory goes through the same loop. A uniform
buffer read at a per-lane index is an AVX2 gather. The ``*_untaken`` kernels put the
operation in a branch no lane takes (a condition the compiler cannot decide): a
texel fetch costs there what it costs outside, a storage load nothing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import wgpu

from gpu_shading.gpu.device import get_gpu

N = 1 << 20  # invocations per dispatch
WG = 64

HEAD = """
enable f16;
@group(0) @binding(0) var<storage, read> a: array<f32>;
@group(0) @binding(1) var<storage, read> a4: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(4) var<storage, read_write> vis: array<atomic<u64>>;
@group(0) @binding(5) var<uniform> table: array<vec4<f32>, 256>;
@group(0) @binding(6) var<storage, read_write> vis32: array<atomic<u32>>;
@group(0) @binding(7) var tex: texture_2d<f32>;
@group(0) @binding(8) var utex: texture_2d<u32>;
var<workgroup> wg: array<vec4<f32>, 64>;
var<workgroup> wgs: array<f32, 256>;
"""

#: name -> (what it does, body computing `acc: f32` from index `j`)
KERNELS = {
    "empty": ("nothing but the final store", "acc = f32(j);"),
    "scalar1": ("one f32 load", "acc = a[j];"),
    "scalar3": (
        "three f32 loads (a packed vec3)",
        "acc = a[3u * (j & 0x3ffffu)] + a[3u * (j & 0x3ffffu) + 1u]"
        " + a[3u * (j & 0x3ffffu) + 2u];",
    ),
    "scalar4": (
        "four f32 loads",
        "acc = a[4u * (j & 0x3ffffu)] + a[4u * (j & 0x3ffffu) + 1u]"
        " + a[4u * (j & 0x3ffffu) + 2u] + a[4u * (j & 0x3ffffu) + 3u];",
    ),
    "vec4": (
        "one vec4<f32> load",
        "let v = a4[j & 0x3ffffu]; acc = v.x + v.y + v.z + v.w;",
    ),
    "vec4x2": (
        "two vec4<f32> loads",
        "let v = a4[j & 0x3ffffu]; let u = a4[(j + 1u) & 0x3ffffu];"
        " acc = v.x + v.y + v.z + v.w + u.x + u.y + u.z + u.w;",
    ),
    "tex_f32x4": (
        "one textureLoad of an rgba32float texture at a per-lane texel",
        "let v = textureLoad(tex, vec2<u32>(j & 1023u, (j >> 10u) & 1023u), 0);"
        " acc = v.x + v.y + v.z + v.w;",
    ),
    "tex_u32x4": (
        "one textureLoad of an rgba32uint texture at a per-lane texel",
        "let v = textureLoad(utex, vec2<u32>(j & 1023u, (j >> 10u) & 1023u), 0);"
        " acc = f32(v.x + v.y + v.z + v.w);",
    ),
    "tex_u32x4x3": (
        "three textureLoads of an rgba32uint texture",
        "let v = textureLoad(utex, vec2<u32>(j & 1023u, (j >> 10u) & 1023u), 0)"
        " + textureLoad(utex, vec2<u32>((j + 1u) & 1023u, (j >> 10u) & 1023u), 0)"
        " + textureLoad(utex, vec2<u32>((j + 2u) & 1023u, (j >> 10u) & 1023u), 0);"
        " acc = f32(v.x + v.y + v.z + v.w);",
    ),
    "uniform_idx": (
        "one f32 load at the same index in every lane",
        "acc = a[0] + f32(j);",
    ),
    "uniform_in_loop": (
        "four f32 loads at the same index in every lane, in a loop",
        "var s = 0.0; for (var k = 0u; k < 4u; k++) { s += a[k]; } acc = s + f32(j);",
    ),
    "uniform_in_if": (
        "one f32 load at the same index in every lane, in a branch every lane takes",
        "acc = f32(j); if (j < 0xffffffffu) { acc += a[0]; }",
    ),
    "uniform_chain": (
        "a load at an index loaded from the same address in every lane",
        "acc = a[u32(a[0]) & 7u] + f32(j);",
    ),
    "ubo_gather": (
        "one vec4 from a uniform array at a per-lane index",
        "let v = table[j & 255u]; acc = v.x + v.y + v.z + v.w;",
    ),
    "ubo_gather1": (
        "one f32 (.x) from a uniform array at a per-lane index",
        "acc = table[j & 255u].x;",
    ),
    "wg_vec4": (
        "one vec4 from workgroup memory",
        "let v = wg[j & 63u]; acc = v.x + v.y + v.z + v.w;",
    ),
    "wg_scalar4": (
        "four f32 from workgroup memory",
        "let k = 4u * (j & 63u);"
        " acc = wgs[k] + wgs[k + 1u] + wgs[k + 2u] + wgs[k + 3u];",
    ),
    "store4": (
        "four f32 stores (besides the final one)",
        "out[4u * j + 1u] = 1.0; out[4u * j + 2u] = 2.0; out[4u * j + 3u] = 3.0;"
        " acc = f32(j);",
    ),
    "atomic_load64": (
        "one u64 atomicLoad",
        "acc = f32(u32(atomicLoad(&vis[j & 0xfffffu]) & 0xfffflu));",
    ),
    "atomic_max64": (
        "one u64 atomicMax, distinct addresses",
        "atomicMax(&vis[j & 0xfffffu], u64(j)); acc = f32(j);",
    ),
    "atomic_max64_same": (
        "one u64 atomicMax, 8 lanes on one cache line",
        "atomicMax(&vis[(j >> 3u) & 0xfffffu], u64(j)); acc = f32(j);",
    ),
    "atomic_max32": (
        "one u32 atomicMax, distinct addresses",
        "atomicMax(&vis32[j & 0xfffffu], j); acc = f32(j);",
    ),
    "atomic_add32_one": (
        "one u32 atomicAdd on a single counter",
        "atomicAdd(&vis32[0], 1u); acc = f32(j);",
    ),
    "tex_u32x4_untaken": (
        "one textureLoad of an rgba32uint texture in a branch no lane takes",
        "acc = f32(j); if (table[0].x < 0.0) {"
        " let v = textureLoad(utex, vec2<u32>(j & 1023u, (j >> 10u) & 1023u), 0);"
        " acc += f32(v.x); }",
    ),
    "tex_u32x4x3_untaken": (
        "three textureLoads of an rgba32uint texture in a branch no lane takes",
        "acc = f32(j); if (table[0].x < 0.0) {"
        " let v = textureLoad(utex, vec2<u32>(j & 1023u, (j >> 10u) & 1023u), 0)"
        " + textureLoad(utex, vec2<u32>((j + 1u) & 1023u, (j >> 10u) & 1023u), 0)"
        " + textureLoad(utex, vec2<u32>((j + 2u) & 1023u, (j >> 10u) & 1023u), 0);"
        " acc += f32(v.x + v.y + v.z + v.w); }",
    ),
    "vec4_untaken": (
        "one vec4<f32> storage load in a branch no lane takes",
        "acc = f32(j); if (table[0].x < 0.0) {"
        " let v = a4[j & 0x3ffffu]; acc += v.x + v.y + v.z + v.w; }",
    ),
    "alu16": (
        "16 steps of f32 arithmetic with a sine",
        "var s = f32(j);"
        + "".join(f" s = s * 1.0001 + sin(s + {k}.0);" for k in range(16))
        + " acc = s;",
    ),
    "alu16_untaken": (
        "the same 16 steps in a branch no lane takes",
        "acc = f32(j); if (table[0].x < 0.0) { var s = acc;"
        + "".join(f" s = s * 1.0001 + sin(s + {k}.0);" for k in range(16))
        + " acc = s; }",
    ),
    "loop8": (
        "8 iterations of arithmetic in a loop",
        "var s = f32(j); for (var k = 0u; k < 8u; k++) { s = s * 1.0001 + 0.5; }"
        " acc = s;",
    ),
    "loop_div": (
        "a loop of (lane % 8) + 1 iterations (divergent: the group runs 8)",
        "var s = f32(j); for (var k = 0u; k <= (j & 7u); k++) { s = s * 1.0001 + 0.5; }"
        " acc = s;",
    ),
}


def source(body: str, rand: bool) -> str:
    # A multiplicative hash, not a table: a shuffled index read from a buffer would
    # add a load of its own.
    index = "(i * 2654435761u) >> 12u" if rand else "i"
    return (
        HEAD
        + f"""
@compute @workgroup_size({WG})
fn main(@builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(local_invocation_index) lid: u32,
        @builtin(num_workgroups) nwg: vec3<u32>) {{
    let i = gid.x + gid.y * nwg.x * {WG}u;
    let j = {index};
    var acc = 0.0;
    {body}
    out[4u * i] = acc;
}}
"""
    ).replace("enable f16;\n", "")


def main() -> int:
    ap = argparse.ArgumentParser(prog="python scripts/llvmpipe_costs.py")
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--only", default="", help="comma-separated kernel names")
    ap.add_argument("--rand", action="store_true", help="shuffled indices only")
    args = ap.parse_args()
    gpu = get_gpu()
    dev = gpu.device
    names = [n for n in args.only.split(",") if n] or list(KERNELS)
    if "empty" not in names:
        names.insert(0, "empty")
    rng = np.random.default_rng(1)
    usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
    bufs = [
        dev.create_buffer_with_data(data=rng.random(N, dtype=np.float32), usage=usage),
        dev.create_buffer_with_data(
            data=rng.random(4 << 18, dtype=np.float32), usage=usage
        ),
        dev.create_buffer_with_data(
            data=rng.permutation(N).astype(np.uint32), usage=usage
        ),
        dev.create_buffer(size=16 * N, usage=usage),
        dev.create_buffer(size=8 * N, usage=usage),
        dev.create_buffer_with_data(
            data=rng.random(1024, dtype=np.float32),
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        ),
        dev.create_buffer(size=4 * N, usage=usage),
    ]
    for fmt, data in (
        (wgpu.TextureFormat.rgba32float, rng.random(4 << 20, dtype=np.float32)),
        (wgpu.TextureFormat.rgba32uint, rng.integers(0, 1 << 20, 4 << 20, np.uint32)),
    ):
        t = dev.create_texture(
            size=(1024, 1024, 1),
            format=fmt,
            usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST,
        )
        dev.queue.write_texture(
            {"texture": t}, data, {"bytes_per_row": 16 * 1024}, (1024, 1024, 1)
        )
        bufs.append(t.create_view())
    done = dev.create_buffer(size=16, usage=wgpu.BufferUsage.COPY_SRC)
    modes = [True] if args.rand else [False, True]
    pipes = {}
    for name in names:
        for rand in modes:
            mod = dev.create_shader_module(code=source(KERNELS[name][1], rand))
            p = dev.create_compute_pipeline(
                layout="auto", compute={"module": mod, "entry_point": "main"}
            )
            # "auto" layouts only bind what the shader uses.
            used = [k for k in range(len(bufs)) if _uses(KERNELS[name][1], k, rand)]
            bg = dev.create_bind_group(
                layout=p.get_bind_group_layout(0),
                entries=[
                    {
                        "binding": k,
                        "resource": bufs[k] if k >= 7 else {"buffer": bufs[k]},
                    }
                    for k in used
                ],
            )
            pipes[(name, rand)] = (p, bg)

    def run(key) -> float:
        p, bg = pipes[key]
        enc = dev.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(p)
        cp.set_bind_group(0, bg)
        cp.dispatch_workgroups(N // WG // 16, 16, 1)
        cp.end()
        t0 = time.perf_counter()
        dev.queue.submit([enc.finish()])
        dev.queue.read_buffer(done)  # waits for the dispatch
        return time.perf_counter() - t0

    for key in pipes:
        run(key)
    best = {k: float("inf") for k in pipes}
    for _ in range(args.runs):
        for key in pipes:
            best[key] = min(best[key], run(key))
    print(
        f"{gpu.info.get('device')}; {N:,} invocations, best of {args.runs}, "
        "ns per invocation above the empty kernel"
    )
    print(f"{'kernel':20s} {'seq':>7s} {'rand':>7s}  what")
    for name in names:
        cols = []
        for rand in (False, True):
            if (name, rand) not in best:
                cols.append("-")
                continue
            t = best[(name, rand)] - (0 if name == "empty" else best[("empty", rand)])
            cols.append(f"{1e9 * t / N:7.2f}")
        print(f"{name:20s} {cols[0]:>7s} {cols[1]:>7s}  {KERNELS[name][0]}")
    return 0


def _uses(body: str, k: int, rand: bool) -> bool:
    names = {
        0: "a[",
        1: "a4[",
        3: "out",
        4: "vis[",
        5: "table",
        6: "vis32",
        7: "(tex,",
        8: "(utex,",
    }
    if k == 2:
        return False
    if k == 3:
        return True
    return names[k] in body and not (k == 0 and "a[" not in body.replace("a4[", ""))


if __name__ == "__main__":
    raise SystemExit(main())
