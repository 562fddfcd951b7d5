"""Kernels of path following: references in ``mrt_mujoco/control/guidance.py``
(``PathSet.project_numpy``, ``PathSet.point_at_numpy``, ``PathSet.bend_numpy``).

A path set is held as padded arrays over bodies and segments: segment starts ``a`` and vectors
``d`` (N, K, 2), lengths and cumulated arc lengths at the starts (N, K), which segments exist
(N, K) and which bodies have a path (N,). ``transport_along`` is the transport term's pull
along the payload's path: reference ``mrt_mujoco/control/transport.py``
``Transport.along_numpy``.
"""

from __future__ import annotations

import math

import numpy as np

from mrt_mujoco.kernels.formation import transport_velocity
from mrt_mujoco.kernels.jit import (
    F8,
    O1,
    O2,
    R1,
    R2,
    R3,
    RB1,
    RB2,
    W1,
    drop_stale_cache,
    kernel,
    types,
)

# transport_along compiles in a kernel of formation.py (jit.drop_stale_cache).
drop_stale_cache(__file__, ("formation.py", "jit.py"))


@kernel(F8(F8, F8, R3, R3, R2, types.int64, types.int64))
def _segment_t(
    x: float, y: float, a: np.ndarray, d: np.ndarray, length: np.ndarray, i: int, m: int
) -> float:
    """Where along segment ``m`` of path ``i`` (0 to 1) the point is closest to (x, y)."""
    dot = (x - a[i, m, 0]) * d[i, m, 0] + (y - a[i, m, 1]) * d[i, m, 1]
    return min(max(dot / max(length[i, m] ** 2, 1e-18), 0.0), 1.0)


@kernel(types.Tuple((O1, O1))(R2, R3, R3, R2, R2, RB2, RB1, W1, F8, F8))
def project(
    xy: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    length: np.ndarray,
    cum: np.ndarray,
    valid: np.ndarray,
    has: np.ndarray,
    progress: np.ndarray,
    back: float,
    ahead: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Arc length of each body's projection on its path within the window round its progress
    (anywhere on the path if none lies there), and its distance from the path (0 and inf
    without a path); ``progress`` advanced in place."""
    n, k = length.shape
    s_best, d_best = np.empty(n), np.empty(n)
    for i in range(n):
        if not has[i]:
            s_best[i] = 0.0
            d_best[i] = np.inf
            continue
        x, y = xy[i, 0], xy[i, 1]
        lo, hi = progress[i] - back, progress[i] + ahead
        in_window = False
        for m in range(k):
            if valid[i, m]:
                t = _segment_t(x, y, a, d, length, i, m)
                s = cum[i, m] + t * length[i, m]
                if s >= lo and s <= hi:
                    in_window = True
                    break
        best_m, best_d, best_s = 0, np.inf, 0.0
        for m in range(k):
            if not valid[i, m]:
                continue
            t = _segment_t(x, y, a, d, length, i, m)
            s = cum[i, m] + t * length[i, m]
            if in_window and not (s >= lo and s <= hi):
                continue
            dist = math.hypot(x - (a[i, m, 0] + t * d[i, m, 0]), y - (a[i, m, 1] + t * d[i, m, 1]))
            if dist < best_d:
                best_m, best_d, best_s = m, dist, s
        if best_d == np.inf:  # numpy's argmin of an all-inf row: the first segment
            t = _segment_t(x, y, a, d, length, i, best_m)
            best_s = cum[i, best_m] + t * length[i, best_m]
        s_best[i] = best_s
        d_best[i] = best_d
        progress[i] = max(progress[i], best_s)
    return s_best, d_best


@kernel(O2(R1, R3, R3, R2, R2, RB2, R1))
def point_at(
    s: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    length: np.ndarray,
    cum: np.ndarray,
    valid: np.ndarray,
    total: np.ndarray,
) -> np.ndarray:
    """Points (N, 2) at arc lengths ``s`` (N,) along each body's path, clamped to it."""
    n, k = length.shape
    out = np.empty((n, 2))
    for i in range(n):
        si = min(max(s[i], 0.0), total[i])
        count = 0
        for m in range(k):
            if valid[i, m] and cum[i, m] <= si:
                count += 1
        m = max(count - 1, 0)
        frac = min(max((si - cum[i, m]) / max(length[i, m], 1e-18), 0.0), 1.0)
        out[i, 0] = a[i, m, 0] + frac * d[i, m, 0]
        out[i, 1] = a[i, m, 1] + frac * d[i, m, 1]
    return out


@kernel(O1(R1, F8, R3, R3, R2, R2, RB2, R1))
def bend(
    s: np.ndarray,
    span: float,
    a: np.ndarray,
    d: np.ndarray,
    length: np.ndarray,
    cum: np.ndarray,
    valid: np.ndarray,
    total: np.ndarray,
) -> np.ndarray:
    """Angle (N,) the path turns between arc lengths ``s`` and ``s + span``."""
    p0 = point_at(s, a, d, length, cum, valid, total)
    p1 = point_at(s + 0.5 * span, a, d, length, cum, valid, total)
    p2 = point_at(s + span, a, d, length, cum, valid, total)
    n = s.shape[0]
    out = np.empty(n)
    for i in range(n):
        ux, uy = p1[i, 0] - p0[i, 0], p1[i, 1] - p0[i, 1]
        vx, vy = p2[i, 0] - p1[i, 0], p2[i, 1] - p1[i, 1]
        # The dot product sums from +0, as numpy's sum does: a zero span gives atan2(0, +0) = 0.
        out[i] = abs(math.atan2(ux * vy - uy * vx, 0.0 + ux * vx + uy * vy))
    return out


@kernel(O1(R1, F8, R1, R1, R3, R3, R2, R2, RB2, R1, F8, F8, F8, F8))
def transport_along(
    reference: np.ndarray,
    s: float,
    progress: np.ndarray,
    goal: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    length: np.ndarray,
    cum: np.ndarray,
    valid: np.ndarray,
    total: np.ndarray,
    lookahead: float,
    gain: float,
    speed: float,
    min_bend_speed: float,
) -> np.ndarray:
    """The transport velocity (2,) of the payload at ``reference`` projected at arc length
    ``s`` on its path (body 0 of the arrays): toward the carrot ``lookahead`` ahead, at
    ``speed`` slowed where the path bends over twice that (to ``min_bend_speed`` of it at a
    right angle or more), or straight at the goal within ``lookahead`` of the path's end."""
    if max(total[0] - progress[0], 0.0) <= lookahead:
        return transport_velocity(reference, goal, gain, speed)
    at = np.array([s])
    carrot = point_at(at + lookahead, a, d, length, cum, valid, total)[0]
    turn = bend(at, 2 * lookahead, a, d, length, cum, valid, total)[0]
    slowed = speed * max(min_bend_speed, math.cos(min(turn, math.pi / 2)))
    return transport_velocity(reference, carrot, gain, slowed)
