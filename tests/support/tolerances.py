"""Every numeric tolerance of the GPU tests, in one table, with the reason for each.

Units: ``*_lsb`` are 8-bit levels of the gamma-encoded image (what a viewer sees);
``*_abs`` / ``*_rel`` are absolute / relative errors of float results in [0, 1].
"""

from __future__ import annotations

from gpu_shading.imagetest import ORACLE_EDGE_DISTANCE_PX, ORACLE_TOLERANCES

#: The image figures against the oracle are the package's own (users' image tests
#: compare with the oracle the same way): gpu_shading/imagetest.py holds them, with
#: the reason for each; their ``atol`` is the 1 LSB of ``*_over_1lsb_fraction``
#: (tests/unit/test_imagetest.py checks).
_PIPELINE = ORACLE_TOLERANCES["pipeline"]
_COMPUTE = ORACLE_TOLERANCES["compute"]

TOLERANCES = {
    # --- lighting twins (tests/gpu/test_lighting_wgsl.py): float32 GPU vs float64 numpy
    # on the same float32 inputs.
    # Vector results (safe_normalize, reflection_vector, dot products): a few float32
    # roundings of values of order 1; llvmpipe's sqrt is correctly rounded, its
    # division may use an approximate reciprocal refined once (~2 ulp).
    "twin_vector_abs": 4e-6,
    # pow(x, n) is exp2(n log2 x): the float32 rounding of x (and of the dot product
    # that made it, ~1e-7 relative) is multiplied by n in the exponent, so the relative
    # error grows like n * 2e-7 (plus llvmpipe's own exp2/log2 error, ~1e-6).
    "twin_pow_rel_per_n": 3e-7,
    "twin_pow_rel": 3e-6,
    "twin_pow_abs": 1e-6,
    # Full shading of one point (five lights summed, then clamped): the sum of the
    # per-term errors above, dominated by pow at n = 120 (120 * 3e-7 relative on a
    # specular term <= 1); measured 1.1e-6 on lavapipe.
    "twin_shade_abs": 4e-5,
    # Cook-Torrance twins (D, Vis, F, the whole term) relative to their value, given
    # the same float32 dot products: a few float32 roundings plus llvmpipe's
    # approximate reciprocal and sqrt (measured < 2e-5).
    "twin_microfacet_rel": 1e-4,
    # ... and the error of a dot product of unit float32 vectors the GPU forms itself
    # (N.H after H = normalize(L + V)): a few float32 ulps of 1. GGX amplifies it by
    # d ln D / d(N.H), up to 4 / alpha^2 at the peak (see test_cook_torrance_twin).
    "twin_dot_abs": 3e-7,
    # --- images (tests/gpu/test_pipeline.py): pipeline vs the float64 oracle, from
    # the package (ORACLE_TOLERANCES["pipeline"]): the largest shading difference on
    # pixels both cover, in 8-bit levels ...
    "image_max_lsb": _PIPELINE.max_lsb,
    # ... and the fraction of the common pixels allowed more than 1 level off.
    "image_over_1lsb_fraction": _PIPELINE.fraction,
    # Coverage and triangle-id mismatches are allowed only where the pixel centre lies
    # within this distance (pixels) of a triangle edge (ORACLE_EDGE_DISTANCE_PX).
    "edge_distance_px": ORACLE_EDGE_DISTANCE_PX,
    # Depth (z_ndc) where both rasterised the same triangle: float32 transform and
    # interpolation of values near 1 (ulp 6e-8) for most pixels ...
    "depth_p99_abs": 1e-5,
    # ... but at silhouettes a nearly edge-on triangle has a steep depth plane, and a
    # one-step (1/256 px) difference in vertex snapping tilts it (measured 9.2e-5).
    "depth_max_abs": 5e-4,
    # --- Gouraud vs Phong highlight (tests/gpu/test_pipeline.py).
    # Phong shading keeps the highlight: the measured peak (linear, before the LUT)
    # lies this close to the analytic peak of the exact sphere. The interpolated
    # normals do reach the peak normal inside face 63, but the pixel grid samples it
    # up to half a pixel (~0.5 degrees of normal, ~1 degree of R.V) away, which costs
    # a shininess-60 lobe up to ~1 % of k_s (measured 0.0030 at 320x240).
    "phong_peak_vs_analytic_abs": 0.01,
    # ... and this close to the oracle's peak (both sample the same pixels).
    "phong_peak_vs_oracle_abs": 2.0 / 255.0,
    # Gouraud loses it: Phong's peak exceeds Gouraud's by at least this fraction of the
    # specular height k_s I_l (the vertices, ~20 degrees from the highlight's normal,
    # see almost none of a shininess-60 lobe; measured 0.975).
    "gouraud_highlight_loss_min": 0.8,
    # --- perspective vs screen-space interpolation on a grazing plane.
    # The pipeline's perspective-minus-screen difference matches the oracle's: mean
    # absolute difference (linear 8-bit levels) of the two difference images; each
    # side is within 1 LSB of the oracle on < 1 % of pixels (measured 0.0006).
    "interp_diff_mean_lsb": 0.05,
    # ... and the effect is large: at least this many levels at its maximum (the
    # grazing-plane scene measures 87 in both backends).
    "interp_effect_min_lsb": 40,
    # --- compute backend (tests/gpu/test_compute.py, tests/gpu/test_compute_raster.py).
    # Shading vs the float64 oracle on pixels both cover with the same triangle, in
    # linear8 levels, from the package (ORACLE_TOLERANCES["compute"]).
    "compute_image_max_lsb": _COMPUTE.max_lsb,
    "compute_over_1lsb_fraction": _COMPUTE.fraction,
    # Depth ties: the GPU interpolates z_ndc in float32 (z rounded to float32, then
    # b = f32(E) / area with ~2 ulp reciprocal error, times |z_k - z_0| <= 1), so two
    # triangles whose float64 depths differ by less than this may be ordered either
    # way (a few float32 ulps of 1.0 = 1.2e-7 each, doubled for the two triangles).
    "compute_depth_tie_abs": 2e-6,
    # A vertex transformed in float32 snaps at most this many 1/256-px grid units
    # from the oracle's float64 snap (for scenes whose window coordinates stay below
    # 2^13 px: float32 x_win * 256 then has >= 2 fractional bits).
    "compute_snap_units": 1,
}
