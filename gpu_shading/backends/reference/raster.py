"""The oracle's raster stage (rules 1-7 of :mod:`gpu_shading.backends.reference`):
clip, snap, orient, rasterize exactly in int64, and the G-buffer."""

from __future__ import annotations

import numpy as np

from ... import camera
from ...frame import GUARD_PX, SUBPIXEL, GBuffer, ScreenTriangles
from ...mesh import DrawData
from ...scene import Scene

#: Pixels expanded per raster batch (bounds peak memory).
BATCH_PIXELS = 1 << 21


# --------------------------------------------------------------------------- geometry


def _planes(width: int, height: int) -> np.ndarray:
    """Clip planes as rows (a, b, c, d): inside where a x + b y + c z + d w >= 0."""
    gx = 1.0 + 2.0 * GUARD_PX / width
    gy = 1.0 + 2.0 * GUARD_PX / height
    return np.array(
        [
            [0, 0, 1, 0],  # near: z >= 0
            [0, 0, -1, 1],  # far: z <= w
            [1, 0, 0, gx],  # x >= -gx w
            [-1, 0, 0, gx],  # x <= gx w
            [0, 1, 0, gy],  # y >= -gy w
            [0, -1, 0, gy],  # y <= gy w
        ],
        dtype=np.float64,
    )


def _clip_polygons(clip: np.ndarray, bary: np.ndarray, planes: np.ndarray):
    """Sutherland-Hodgman on a batch of triangles, vectorised over the batch.

    clip: [K, 3, 4], bary: [K, 3, 3]. Returns polygons [K, 9, 4], [K, 9, 3], counts [K].
    """
    K = len(clip)
    cap = 3 + len(planes)
    poly = np.zeros((K, cap, 4))
    pb = np.zeros((K, cap, 3))
    poly[:, :3], pb[:, :3] = clip, bary
    count = np.full(K, 3)
    rows = np.arange(K)
    for plane in planes:
        d = poly @ plane
        out = np.zeros_like(poly)
        ob = np.zeros_like(pb)
        oc = np.zeros(K, dtype=np.int64)
        for i in range(cap):
            active = i < count
            j = np.where(i + 1 < count, i + 1, 0)
            di, dj = d[:, i], d[rows, j]
            vi, vj = poly[:, i], poly[rows, j]
            bi, bj = pb[:, i], pb[rows, j]
            keep = active & (di >= 0)
            out[rows[keep], oc[keep]] = vi[keep]
            ob[rows[keep], oc[keep]] = bi[keep]
            oc += keep
            cross = active & ((di >= 0) != (dj >= 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(cross, di / np.where(cross, di - dj, 1.0), 0.0)
            vx = vi + t[:, None] * (vj - vi)
            bx = bi + t[:, None] * (bj - bi)
            out[rows[cross], oc[cross]] = vx[cross]
            ob[rows[cross], oc[cross]] = bx[cross]
            oc += cross
        poly, pb, count = out, ob, oc
    return poly, pb, count


def clip_triangles(clip_v: np.ndarray, faces: np.ndarray, width: int, height: int):
    """Cull and clip the scene's triangles in clip space.

    clip_v: float64 [N, 4]; faces: int64 [M, 3]. Returns (clip [T, 3, 4],
    bary [T, 3, 3], face [T]) of triangles that lie inside every clip plane.
    """
    planes = _planes(width, height)
    tri = clip_v[faces]  # [M, 3, 4]
    d = tri @ planes.T  # [M, 3, 6]
    outside_all = (d < 0).all(axis=1).any(axis=1)
    needs_clip = (d < 0).any(axis=(1, 2)) & ~outside_all
    inside = ~outside_all & ~needs_clip
    eye3 = np.broadcast_to(np.eye(3), (int(inside.sum()), 3, 3))
    clip_l, bary_l, face_l = [tri[inside]], [eye3], [np.nonzero(inside)[0]]
    idx = np.nonzero(needs_clip)[0]
    if len(idx):
        poly, pb, count = _clip_polygons(
            tri[idx], np.broadcast_to(np.eye(3), (len(idx), 3, 3)).copy(), planes
        )
        for k in range(1, poly.shape[1] - 1):  # fan from vertex 0
            ok = count >= k + 2
            if not ok.any():
                break
            sel = [0, k, k + 1]
            clip_l.append(poly[ok][:, sel])
            bary_l.append(pb[ok][:, sel])
            face_l.append(idx[ok])
    return (
        np.concatenate(clip_l),
        np.concatenate(bary_l),
        np.concatenate(face_l).astype(np.int64),
    )


def snap(clip: np.ndarray, width: int, height: int):
    """Perspective divide, viewport and snapping of clip-space vertices [..., 4].

    Returns (X, Y int64 in 1/256 px, z_ndc float64)."""
    w = clip[..., 3]
    x_win = (clip[..., 0] / w + 1.0) * (0.5 * width)
    y_win = (1.0 - clip[..., 1] / w) * (0.5 * height)
    X = np.floor(x_win * SUBPIXEL + 0.5).astype(np.int64)
    Y = np.floor(y_win * SUBPIXEL + 0.5).astype(np.int64)
    return X, Y, clip[..., 2] / w


def setup(draw: DrawData, scene: Scene) -> ScreenTriangles:
    """Transform, clip, snap and orient the scene's triangles (steps 1-5)."""
    W, H = scene.output.width, scene.output.height
    m = camera.clip_from_world(scene.camera, W, H)
    P = np.concatenate([draw.positions, np.ones((len(draw.positions), 1))], axis=1)
    clip_v = P @ m.T
    clip, bary, face = clip_triangles(clip_v, draw.faces, W, H)
    X, Y, z = snap(clip, W, H)
    return orient(X, Y, z, clip[..., 3], face, bary, scene.shading.cull_backfaces)


def signed_area(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Twice the signed area in window coordinates (int64 [T]); front faces < 0."""
    return (X[:, 1] - X[:, 0]) * (Y[:, 2] - Y[:, 0]) - (Y[:, 1] - Y[:, 0]) * (
        X[:, 2] - X[:, 0]
    )


def orient(X, Y, z, w, face, bary, cull_backfaces: bool) -> ScreenTriangles:
    """Drop degenerate (and, when culling, back-facing) triangles; reorder the rest
    to positive signed area."""
    area = signed_area(X, Y)
    keep = (area < 0) if cull_backfaces else (area != 0)
    flip = area[keep] < 0
    order = np.where(flip[:, None], [0, 2, 1], [0, 1, 2])

    def take(a):
        a = a[keep]
        return np.take_along_axis(
            a, order.reshape(order.shape + (1,) * (a.ndim - 2)), axis=1
        )

    return ScreenTriangles(take(X), take(Y), take(z), take(w), face[keep], take(bary))


# --------------------------------------------------------------------------- raster


def _top_left(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    return ((dy == 0) & (dx > 0)) | (dy < 0)


def rasterize(tris: ScreenTriangles, width: int, height: int):
    """Exact integer rasterization with the top-left rule and a depth test.

    Returns (tri_index int64 [H, W] into ``tris`` (-1 empty), depth float64 [H, W],
    b float64 [H, W, 3] screen-space barycentrics in the winning screen triangle).
    """
    X, Y = tris.X, tris.Y
    T = len(X)
    best_z = np.full(width * height, np.inf)
    best_t = np.full(width * height, -1, dtype=np.int64)
    best_key = np.full(width * height, np.iinfo(np.int64).max, dtype=np.int64)
    best_b = np.zeros((width * height, 3))
    if T == 0:
        return (
            best_t.reshape(height, width),
            best_z.reshape(height, width),
            best_b.reshape(height, width, 3),
        )
    half = SUBPIXEL // 2
    # Pixel index ranges whose centres (256 i + 128) lie inside the bounding box.
    x0 = np.maximum(0, -((half - X.min(axis=1)) // SUBPIXEL))
    x1 = np.minimum(width - 1, (X.max(axis=1) - half) // SUBPIXEL)
    y0 = np.maximum(0, -((half - Y.min(axis=1)) // SUBPIXEL))
    y1 = np.minimum(height - 1, (Y.max(axis=1) - half) // SUBPIXEL)
    nx = np.maximum(0, x1 - x0 + 1)
    ny = np.maximum(0, y1 - y0 + 1)
    live = np.nonzero((nx > 0) & (ny > 0))[0]
    # Work items: (triangle, first row, rows) with at most BATCH_PIXELS pixels each.
    band = np.maximum(1, BATCH_PIXELS // np.maximum(nx[live], 1))
    n_bands = -(-ny[live] // band)
    item_t = np.repeat(live, n_bands)
    k = np.arange(len(item_t)) - np.repeat(np.cumsum(n_bands) - n_bands, n_bands)
    item_band = np.repeat(band, n_bands)
    item_y0 = y0[item_t] + k * item_band
    item_ny = np.minimum(item_band, y1[item_t] - item_y0 + 1)
    item_px = nx[item_t] * item_ny

    area = signed_area(X, Y).astype(np.float64)
    edges = [(1, 2), (2, 0), (0, 1)]  # w_k is the edge opposite vertex k
    dX = np.stack([X[:, b] - X[:, a] for a, b in edges], axis=1)
    dY = np.stack([Y[:, b] - Y[:, a] for a, b in edges], axis=1)
    bias = np.where(_top_left(dX, dY), 0, -1)  # E + bias >= 0 <=> inside

    start = 0
    cum = np.cumsum(item_px)
    while start < len(item_t):
        stop = int(
            np.searchsorted(
                cum, (cum[start - 1] if start else 0) + BATCH_PIXELS, side="right"
            )
        )
        stop = max(stop, start + 1)
        it = slice(start, stop)
        t_i, cnt = item_t[it], item_px[it]
        t = np.repeat(t_i, cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        ncols = nx[t]
        px = x0[t] + local % ncols
        py = np.repeat(item_y0[it], cnt) + local // ncols
        PX = px * SUBPIXEL + half
        PY = py * SUBPIXEL + half
        inside = np.ones(len(t), dtype=bool)
        E = np.empty((len(t), 3), dtype=np.int64)
        for e, (a, _) in enumerate(edges):
            E[:, e] = dX[t, e] * (PY - Y[t, a]) - dY[t, e] * (PX - X[t, a])
            inside &= E[:, e] + bias[t, e] >= 0
        t, px, py, E = t[inside], px[inside], py[inside], E[inside]
        b = E / area[t, None]
        # z0 + b1 (z1 - z0) + b2 (z2 - z0): exact for a triangle of constant depth, so
        # coplanar triangles tie exactly and the lower index wins.
        zt = tris.z[t]
        z = zt[:, 0] + b[:, 1] * (zt[:, 1] - zt[:, 0]) + b[:, 2] * (zt[:, 2] - zt[:, 0])
        pix = py * width + px
        key = tris.face[t]
        # Within the batch: lowest depth, then lowest triangle index, per pixel.
        o = np.lexsort((key, z, pix))
        pix, z, key, t, b = pix[o], z[o], key[o], t[o], b[o]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        pix, z, key, t, b = pix[first], z[first], key[first], t[first], b[first]
        better = (z < best_z[pix]) | ((z == best_z[pix]) & (key < best_key[pix]))
        p = pix[better]
        best_z[p], best_key[p], best_t[p], best_b[p] = (
            z[better],
            key[better],
            t[better],
            b[better],
        )
        start = stop
    return (
        best_t.reshape(height, width),
        best_z.reshape(height, width),
        best_b.reshape(height, width, 3),
    )


def gbuffer(
    draw: DrawData, scene: Scene, tris: ScreenTriangles | None = None
) -> GBuffer:
    """Rasterize the scene: coverage, depth, original triangle id and barycentrics."""
    W, H = scene.output.width, scene.output.height
    if tris is None:
        tris = setup(draw, scene)
    t, depth, b = rasterize(tris, W, H)
    cov = t >= 0
    tc = t[cov]
    bc = b[cov]
    if scene.shading.interpolation == "perspective":
        # Perspective-correct: interpolate attribute/w and 1/w linearly on screen.
        q = bc / tris.w[tc]
        bc = q / np.sum(q, axis=1, keepdims=True)
    # Map the screen triangle's barycentrics to the original triangle's.
    B = np.einsum("pk,pkj->pj", bc, tris.bary[tc])
    tri_id = np.full((H, W), -1, dtype=np.int64)
    tri_id[cov] = tris.face[tc]
    bary = np.zeros((H, W, 3))
    bary[cov] = B
    return GBuffer(coverage=cov, depth=depth, triangle_id=tri_id, bary=bary)
