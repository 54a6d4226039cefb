"""The compute shade pass, piece by piece.

    python scripts/wgsl_ab.py large scripts/ab/shade.py


Each variant replaces one piece of compute/shade.wgsl's Phong path by a constant."""

S = "compute/shade.wgsl"

VARIANTS = {
    # Barycentrics and depth from the exact edge functions.
    "no pixel_hit": [
        (
            S,
            "    let h = pixel_hit(slot, x, y);",
            "    let h = PixelHit(vec3<f32>(0.3, f32(x & 1), 0.4), f32(y) * 1e-3);",
        )
    ],
    # The clipped-fan barycentric mapping (run for every pixel on llvmpipe).
    "no clip_bary": [
        (
            S,
            "    if (slot >= S.n_faces) {\n"
            "        let cb = clip_bary[slot - S.n_faces];\n"
            "        return PixelHit(b.x * cb.b0.xyz + b.y * cb.b1.xyz"
            " + b.z * cb.b2.xyz, z);\n    }",
            "",
        )
    ],
    # The surface point unprojected from the pixel centre.
    "no unprojection": [
        (
            S,
            "            P = surface_point(x, y, h.z);",
            "            P = vec3<f32>(0.0, 0.0, -2.0);",
        )
    ],
    # The illumination model.
    "no lighting": [
        (
            S,
            "        c = shade_point(P, N, C, face_material[face]);",
            "        c = N * 0.5 + P * 0.1 + C;",
        )
    ],
}
