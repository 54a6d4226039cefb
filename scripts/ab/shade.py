"""The compute shade pass, piece by piece.

    python scripts/wgsl_ab.py large scripts/ab/shade.py


Each variant replaces one piece of compute/shade.wgsl's Phong path (shade_at and
pixel_hit, which the per-pixel and the quad entry share) by a constant. The clipped-fan
mapping is compiled out where no face can be clipped (CLIPPED = false: the bench
scenes), so its variant changes nothing there."""

S = "compute/shade.wgsl"

VARIANTS = {
    # Barycentrics and depth from the exact edge functions.
    "no pixel_hit": [
        (
            S,
            "    let h = pixel_hit(d, x, y);",
            "    let h = PixelHit(vec3<f32>(0.3, f32(x & 1), 0.4), f32(y) * 1e-3);",
        )
    ],
    # The clipped-fan barycentric mapping (run for every pixel on llvmpipe).
    "no clip_bary": [
        (
            S,
            "    if (CLIPPED && d.slot >= S.n_faces) {\n"
            "        let cb = d.cb;\n"
            "        return PixelHit(b.x * cb.b0.xyz + b.y * cb.b1.xyz"
            " + b.z * cb.b2.xyz, z);\n    }",
            "",
        )
    ],
    # The surface point unprojected from the pixel centre.
    "no unprojection": [
        (
            S,
            "        P = surface_point(x, y, h.z);",
            "        P = vec3<f32>(0.0, 0.0, -2.0);",
        )
    ],
    # The illumination model.
    "no lighting": [
        (
            S,
            "    return Shaded(shade_point(P, N, C, d.material), B);",
            "    return Shaded(N * 0.5 + P * 0.1 + C, B);",
        )
    ],
}
