"""Kernel of the command pipeline's usual step, one call from nominal velocities to wheel
speeds: reference ``mrt_mujoco/control/pipeline.py`` ``CommandPipeline.from_si_numpy`` (the
same stages, each a kernel of its own: the look-ahead points, the safety filter's check, the
single-integrator-to-unicycle mapping, the saturated wheel speeds and the wheel loop).

When the filter's check finds a barrier row broken, the kernel stops after the check and
returns what the QP needs; the pipeline solves it and finishes the step stage by stage.
"""

from __future__ import annotations

import numpy as np

from mrt_mujoco.kernels.barrier import check
from mrt_mujoco.kernels.drive import (
    lookahead_points,
    saturated_wheel_speeds,
    si_to_unicycle,
    wheel_loop_step,
)
from mrt_mujoco.kernels.jit import (
    B1,
    F8,
    I8,
    O1,
    O2,
    OB1,
    OB2,
    R1,
    R2,
    RB1,
    W2,
    drop_stale_cache,
    kernel,
    ro,
    types,
)
from mrt_mujoco.kernels.vectors import same

# The kernel below compiles in kernels of these files (jit.drop_stale_cache).
drop_stale_cache(__file__, ("barrier.py", "drive.py", "vectors.py", "jit.py"))


@kernel(
    types.Tuple((B1, O2, O2, OB1, OB2, O1, O1, O1, B1, B1))(
        R2, R2, R1, R1, B1, RB1, B1, F8, F8,  # poses, u, (v, w), pinned, d, dt
        B1, F8, F8, ro(I8, 1), ro(I8, 1), R2, R1, R1, F8, F8,  # the filter
        F8, F8, F8,  # the wheels
        B1, R2, W2, W2, W2, W2, I8, F8, F8, F8,  # the wheel loop
    )
)  # fmt: skip
def command(
    poses: np.ndarray,
    u_nominal: np.ndarray,
    v_given: np.ndarray,
    w_given: np.ndarray,
    given: bool,
    pinned: np.ndarray,
    any_pinned: bool,
    projection: float,
    dt: float,
    filtered: bool,
    v_max: float,
    detection: float,
    pair_a: np.ndarray,
    pair_b: np.ndarray,
    obstacles: np.ndarray,
    reach: np.ndarray,
    inner: np.ndarray,
    gain: float,
    margin: float,
    wheel_radius: float,
    axle_length: float,
    max_wheel_speed: float,
    looped: bool,
    measured: np.ndarray,
    integral: np.ndarray,
    last_desired: np.ndarray,
    last_sent: np.ndarray,
    before: np.ndarray,
    calls: int,
    gain_dt: float,
    limit: float,
    steady: float,
) -> tuple[
    bool,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    bool,
    bool,
]:
    """(broken, u, points, circle rows, wall rows, wheels (2N,), v, w, changed, saturated).

    ``given``: ``(v_given, w_given)`` are the unicycle commands ``u_nominal`` came from, used
    as they are when the filter leaves the command unchanged. With ``filtered`` the filter's
    check runs on the look-ahead points; if it finds a row broken, ``broken`` is True and
    only ``u``, ``points`` and the rows are set (the wheel loop's state is left as it was).
    """
    xy = poses[:, :2]
    theta = np.ascontiguousarray(poses[:, 2])
    n = theta.shape[0]
    points = lookahead_points(xy, theta, projection)
    u = u_nominal.copy()
    circle = np.zeros(0, dtype=np.bool_)
    wall = np.zeros((0, 4), dtype=np.bool_)
    changed = False
    if filtered:
        u, circle, wall, broken = check(
            u_nominal, pinned, v_max, points, dt, detection, pair_a, pair_b, obstacles, reach,
            inner, gain, margin,
        )  # fmt: skip
        if broken:
            empty = np.zeros(0)
            return True, u, points, circle, wall, empty, empty, empty, False, False
        changed = not same(u, u_nominal)
    if given and not changed:
        v, w = v_given.copy(), w_given.copy()
    else:
        v, w = si_to_unicycle(u, theta, projection)
    if any_pinned:
        for i in range(n):
            if pinned[i]:
                v[i] = w[i] = 0.0
    wheels, exceeded = saturated_wheel_speeds(v, w, wheel_radius, axle_length, max_wheel_speed)
    if looped:
        wheels = wheel_loop_step(
            wheels, measured, pinned, integral, last_desired, last_sent, before, calls, gain_dt,
            limit, max_wheel_speed, steady,
        )  # fmt: skip
    return False, u, points, circle, wall, wheels.reshape(-1), v, w, changed, exceeded.any()
