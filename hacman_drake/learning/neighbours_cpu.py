"""CPU kernels (numba) for the xyz-only sampling steps: farthest-point sampling, ball query, k-NN.

The dense torch versions in `pointnet2.py` build (B, m, n) distance tensors; on a GPU that is
free, on two CPU cores it was half of an update (10M-element tensors written and re-read several
times per query). These loops touch each (centre, point) pair once, stop a ball query as soon as
it has k neighbours, and keep nothing but the answer. Results equal the dense versions' (same
"lowest index first" ball semantics, same nearest-first k-NN order, ties to the lower index).
`AVAILABLE` is False when numba is missing; callers then use the torch versions.
"""

from __future__ import annotations

import numpy as np

try:
    import numba as nb
    # numba's own pool (no TBB/OpenMP runtime to clash with torch's); calls come from one thread
    nb.config.THREADING_LAYER = "workqueue"
    AVAILABLE = True
except ImportError:  # pragma: no cover - numba is a pinned dependency; the torch path still works
    nb = None
    AVAILABLE = False


def _njit(**kw):
    def deco(f):
        return nb.njit(cache=True, nogil=True, **kw)(f) if AVAILABLE else f
    return deco


_prange = nb.prange if AVAILABLE else range


@_njit(parallel=True)
def _ball_query(pos, valid, ctr, r2, k, out, cnt):  # pragma: no cover - compiled
    b_, m = ctr.shape[0], ctr.shape[1]
    n = pos.shape[1]
    for bm in _prange(b_ * m):
        b = bm // m
        j = bm - b * m
        cx, cy, cz = ctr[b, j, 0], ctr[b, j, 1], ctr[b, j, 2]
        c = 0
        for i in range(n):
            if valid[b, i]:
                dx = pos[b, i, 0] - cx
                dy = pos[b, i, 1] - cy
                dz = pos[b, i, 2] - cz
                if dx * dx + dy * dy + dz * dz <= r2:
                    out[b, j, c] = i
                    c += 1
                    if c == k:
                        break
        cnt[b, j] = c
        first = out[b, j, 0] if c > 0 else 0
        for q in range(c, k):
            out[b, j, q] = first


@_njit(parallel=True)
def _knn(src_t, pen, dst_t, k, idx, w):  # pragma: no cover - compiled
    """src_t (B,3,m), dst_t (B,3,n) coordinate-major so the distance loop vectorises; pen (B,m)
    is 0 for valid sources, inf for padding."""
    b_, m, n = src_t.shape[0], src_t.shape[2], dst_t.shape[2]
    for b in _prange(b_):
        d = np.empty(m, np.float32)
        bd = np.empty(k, np.float32)
        bi = np.empty(k, np.int64)
        sx, sy, sz, pp = src_t[b, 0], src_t[b, 1], src_t[b, 2], pen[b]
        for i in range(n):
            x, y, z = dst_t[b, 0, i], dst_t[b, 1, i], dst_t[b, 2, i]
            for j in range(m):
                dx = sx[j] - x
                dy = sy[j] - y
                dz = sz[j] - z
                d[j] = dx * dx + dy * dy + dz * dz + pp[j]
            for q in range(k):
                bd[q] = np.inf
                bi[q] = 0
            worst = np.inf
            for j in range(m):
                dj = d[j]
                if dj < worst:  # insert, keeping the k best sorted (strict: ties keep the lower index)
                    q = k - 1
                    while q > 0 and bd[q - 1] > dj:
                        bd[q] = bd[q - 1]
                        bi[q] = bi[q - 1]
                        q -= 1
                    bd[q] = dj
                    bi[q] = j
                    worst = bd[k - 1]
            # normalised inverse squared distances (as PyG's knn_interpolate); 0 for missing sources
            tot = 0.0
            for q in range(k):
                wq = 1.0 / max(bd[q], 1e-16) if bd[q] < np.inf else 0.0
                w[b, i, q] = wq
                tot += wq
            tot = max(tot, 1e-30)
            for q in range(k):
                w[b, i, q] = w[b, i, q] / tot
                idx[b, i, q] = bi[q]


@_njit(parallel=True)
def _fps(pos, valid, m, out):  # pragma: no cover - compiled
    b_, n = pos.shape[0], pos.shape[1]
    for b in _prange(b_):
        dist = np.empty(n, np.float32)
        far = 0
        for i in range(n):
            if valid[b, i]:
                far = i
                break
        for i in range(n):
            dist[i] = np.inf if valid[b, i] else -1.0
        for s in range(m):
            out[b, s] = far
            fx, fy, fz = pos[b, far, 0], pos[b, far, 1], pos[b, far, 2]
            best, best_i = -np.inf, 0
            for i in range(n):
                if valid[b, i]:
                    dx = pos[b, i, 0] - fx
                    dy = pos[b, i, 1] - fy
                    dz = pos[b, i, 2] - fz
                    d = dx * dx + dy * dy + dz * dz
                    if d < dist[i]:
                        dist[i] = d
                if dist[i] > best:  # first maximum, as torch.argmax
                    best, best_i = dist[i], i
            far = best_i


def set_threads(n: int) -> None:
    """Use n threads in the kernels (the trainer passes torch's thread count)."""
    if AVAILABLE:
        nb.set_num_threads(max(1, min(n, nb.config.NUMBA_NUM_THREADS)))


def _coords_first(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.transpose(np.asarray(a, np.float32), (0, 2, 1)))


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def ball_query(pos: np.ndarray, valid: np.ndarray, ctr: np.ndarray, radius: float, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(idx (B,m,k) int64, count (B,m)); slots past the count repeat the first neighbour."""
    b, m = ctr.shape[:2]
    out = np.zeros((b, m, k), np.int64)
    cnt = np.zeros((b, m), np.int64)
    _ball_query(_f32(pos), np.ascontiguousarray(valid, np.bool_), _f32(ctr), np.float32(radius * radius), k, out, cnt)
    return out, cnt


def knn_weights(src: np.ndarray, src_valid: np.ndarray, dst: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(idx (B,n,k) int64 nearest first, weights (B,n,k) float32 ~ 1/d^2 summing to 1)."""
    b, n = dst.shape[:2]
    idx = np.zeros((b, n, k), np.int64)
    w = np.zeros((b, n, k), np.float32)
    pen = np.where(np.asarray(src_valid, bool), np.float32(0), np.float32(np.inf)).astype(np.float32)
    _knn(_coords_first(src), pen, _coords_first(dst), k, idx, w)
    return idx, w


def farthest_point_sample(pos: np.ndarray, valid: np.ndarray, m: int) -> np.ndarray:
    """Indices (B, m) int64, as pointnet2.farthest_point_sample (starts at the first valid point)."""
    out = np.zeros((pos.shape[0], m), np.int64)
    _fps(_f32(pos), np.ascontiguousarray(valid, np.bool_), m, out)
    return out
