// Provides the passes before the compute backend's shade pass (compute/shade.wgsl),
// the same for every shading mode and light set (one module, compiled once):
//   gather          per pixel: the background written at once, each covered pixel
//                   listed (llvmpipe runs every lane of a SIMD group through the
//                   shading code, so a background pixel shaded in place would cost as
//                   much as a covered one)
//   args_shade      the indirect dispatch size of the shade pass over that list
// and the one after it:
//   pack_rgb        the RGBA8 image as tightly packed RGB8 (what the host returns), so
//                   the host reads back 3 bytes a pixel and copies nothing
// Override constant: EXTRAS (also write the linear colour and barycentrics).
//
// #include compute/shade_bindings.wgsl

override EXTRAS: bool = false;

// Each invocation looks at a run of GATHER_RUN pixels, counts the covered ones, takes
// a range of the list with one atomic and lists them there (llvmpipe runs workgroup
// barriers and workgroup atomics slowly: a workgroup-wide count cost about 3x this).
const GATHER_RUN: u32 = 16u;

fn is_hit(v: vec2<u32>) -> bool {
    return (v.x | v.y) != 0u;
}

@compute @workgroup_size(64)
fn gather(@builtin(global_invocation_id) gid: vec3<u32>,
          @builtin(num_workgroups) nwg: vec3<u32>) {
    let run = gid.x + gid.y * nwg.x * WG;
    let npx = S.width * S.height;
    let p0 = run * GATHER_RUN;
    if (p0 >= npx) {
        return;
    }
    let p1 = min(p0 + GATHER_RUN, npx);
    var covered = 0u;  // bit j: pixel p0 + j
    for (var pix = p0; pix < p1; pix++) {
        if (is_hit(vis[pix])) {
            covered |= 1u << (pix - p0);
        } else {
            image[pix] = S.background_rgba8;
            if (EXTRAS) {
                linear_out[pix] = vec4<f32>(S.background, 0.0);
                bary_out[pix] = vec4<f32>(0.0);
            }
        }
    }
    if (covered == 0u) {
        return;
    }
    var k = atomicAdd(&pix_count[0], countOneBits(covered));
    while (covered != 0u) {
        let j = firstTrailingBit(covered);
        pixels[k] = p0 + j;
        k++;
        covered &= covered - 1u;
    }
}

@compute @workgroup_size(1)
fn args_shade() {
    let d = dispatch_size((atomicLoad(&pix_count[0]) + WG - 1u) / WG);
    shade_args[0] = d.x;
    shade_args[1] = d.y;
    shade_args[2] = d.z;
}


// Four pixels a, b, c, d (RGBA8 words, red in the low byte) become three words of
// packed RGB8: (a.rgb b.r) (b.gb c.rg) (c.b d.rgb). Pixels past the end repeat the last.
@compute @workgroup_size(64)
fn pack_rgb(@builtin(global_invocation_id) gid: vec3<u32>,
            @builtin(num_workgroups) nwg: vec3<u32>) {
    let j = gid.x + gid.y * nwg.x * WG;
    let npx = S.width * S.height;
    let p0 = 4u * j;
    if (p0 >= npx) {
        return;
    }
    let last = npx - 1u;
    let a = image[p0];
    let b = image[min(p0 + 1u, last)];
    let c = image[min(p0 + 2u, last)];
    let d = image[min(p0 + 3u, last)];
    rgb_out[3u * j] = (a & 0xffffffu) | (b << 24u);
    rgb_out[3u * j + 1u] = ((b >> 8u) & 0xffffu) | (c << 16u);
    rgb_out[3u * j + 2u] = ((c >> 16u) & 0xffu) | (d << 8u);
}
