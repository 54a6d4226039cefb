// Provides the passes before the compute backend's shade pass (compute/shade.wgsl),
// the same for every shading mode and light set (one module, compiled once):
//   gather          per pixel: the background written at once, each covered pixel
//                   listed (llvmpipe runs every lane of a SIMD group through the
//                   shading code, so a background pixel shaded in place would cost as
//                   much as a covered one); with QUADS (an unsplit mesh) each quad of
//                   four pixels that holds a covered one, the other quads' packed RGB8
//                   words written
//   args_shade      the indirect dispatch size of the shade pass over that list
// and, for the per-pixel path, the one after it:
//   pack_rgb        the RGBA8 image as tightly packed RGB8 (what the host returns), so
//                   the host reads back 3 bytes a pixel and copies nothing
// Override constants: EXTRAS (also write the linear colour and barycentrics), QUADS.
//
// #include compute/shade_bindings.wgsl

override EXTRAS: bool = false;

// Each invocation looks at a run of GATHER_RUN pixels, counts the covered ones, takes
// a range of the list with one atomic and lists them there (llvmpipe runs workgroup
// barriers and workgroup atomics slowly: a workgroup-wide count cost about 3x this).
// With QUADS (an unsplit mesh) it lists the run's quads -- four consecutive pixels,
// three words of the packed RGB8 image -- that hold a covered pixel, for shade_quads,
// and writes the background quads' words itself; no RGBA8 image, no pack_rgb.
const GATHER_RUN: u32 = 16u;
override QUADS: bool = false;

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
        if (is_hit(vis_low(pix))) {
            covered |= 1u << (pix - p0);
        } else {
            if (!QUADS) {
                image[pix] = S.background_rgba8;
            }
            if (EXTRAS) {
                linear_out[pix] = vec4<f32>(S.background, 0.0);
                bary_out[pix] = vec4<f32>(0.0);
            }
        }
    }
    // What is listed: bit j of `listed` is item first + j (a pixel, or with QUADS a
    // quad: p0 / 4 is a multiple of 4).
    var listed = covered;
    var first = p0;
    if (QUADS) {
        listed = 0u;
        first = p0 / 4u;
        let bg = S.background_rgba8;
        let words = rgb_words(bg, bg, bg, bg);
        for (var q = 0u; 4u * q < p1 - p0; q++) {
            if (((covered >> (4u * q)) & 0xfu) != 0u) {
                listed |= 1u << q;
            } else {
                put_rgb_words(first + q, words);
            }
        }
    }
    if (listed == 0u) {
        return;
    }
    var k = atomicAdd(&pix_count[0], countOneBits(listed));
    while (listed != 0u) {
        let j = firstTrailingBit(listed);
        pixels[k] = first + j;
        k++;
        listed &= listed - 1u;
    }
}

@compute @workgroup_size(1)
fn args_shade() {
    let d = dispatch_size((atomicLoad(&pix_count[0]) + WG - 1u) / WG);
    shade_args[0] = d.x;
    shade_args[1] = d.y;
    shade_args[2] = d.z;
}


// One workgroup's invocation j packs pixels 4j .. 4j + 3 of the RGBA8 image (the
// per-pixel path; pixels past the end repeat the last).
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
    put_rgb_words(j, rgb_words(image[p0], image[min(p0 + 1u, last)],
                               image[min(p0 + 2u, last)], image[min(p0 + 3u, last)]));
}
