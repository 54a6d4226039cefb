// Provides `classify`, the geometry pass of the raster stage fed given triangles
// (gpu_shading.testing.ComputeRaster), in place of transform, setup and clip: the
// host uploaded snapped triangles of positive area into slots [0, n_faces) (and, for
// rule_exact.wgsl, their fixed-point depths, clip_capacity 0); the reciprocal area is
// computed here, as screen_tri computes it, and each triangle is classified and, if
// small, rasterized at once, as setup does.
// Composed after a raster module's entry file (raster_wide64_vis64_exact.wgsl, ...),
// whose rule, wide-integer and visibility files it then shares; alone it takes the
// first alternative of each.
//
// #include compute/raster.wgsl

@compute @workgroup_size(64)
fn classify(@builtin(global_invocation_id) gid: vec3<u32>,
            @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = gid.x + gid.y * nwg.x * WG;
    if (s >= P.r.n_faces) {
        return;
    }
    // Slot s's record (face_record: clip_capacity is 0 here).
    let r = face_record(s);
    var t = tris[r];
    t.inv_area = 1.0 / wide_to_f32(twice_area(t.X, t.Y));
    tris[r] = t;
    classify_and_raster(r, t, depth_plane(r, t));
}
