"""The seed report's Figures 5-8 and 10, reproduced from computation and MuJoCo runs.

* Fig. 5, heading-loop step response: the closed-loop transfer function of the PID on an
  integrator plant (:mod:`mrt_mujoco.pid`) against the heading MEASURED on one MuJoCo robot
  turning in place, driven every control period by the seed's discrete PID through the wheel
  servos (forward speed 0, ``omega`` mapped to wheels by :func:`drive.unicycle_to_wheels`).
* Fig. 8, bias rejection: the same robot with a constant bias on its wheel commands (+b right,
  -b left: a yaw-rate disturbance), with and without the integral term.
* Fig. 6 and 7, approach trajectories and desired vs actual headings, and Fig. 10, snapshots of
  formation and transport (rendered offscreen), all from one run of the mission.

Run ``python -m mrt_mujoco.analysis --figures DIR [--scenario FILE]``; see :func:`write_figures`.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

# Offscreen rendering needs a headless GL backend, chosen when mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from mrt_mujoco import drive, pid, potential_fields
from mrt_mujoco.environment import make_environment, quat_yaw
from mrt_mujoco.mission import run_mission
from mrt_mujoco.policy import Step, cage_radius
from mrt_mujoco.scenario import (
    AXLE_LENGTH,
    MAX_WHEEL_SPEED,
    ROBOT_RADIUS,
    WHEEL_RADIUS,
    PidConfig,
    Scenario,
    load_scenario,
    scenario_from_dict,
)
from mrt_mujoco.supervisor import Mode

DEFAULT_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "hexagon.yaml"
DPI = 96
# Step of the turn-in-place runs (rad) that drives omega into its limit (Fig. 5, dotted).
LARGE_STEP = 1.0
STEP_HORIZON = 4.0  # s
# Fig. 8: bias (rad/s) added to the right wheel's command and taken from the left one's.
WHEEL_BIAS = 2.0
BIAS_TARGETS = ((0.0, 0.5), (5.0, 1.0))  # (from time s, desired heading rad)
BIAS_HORIZON = 10.0  # s
# Fig. 10 (b) is taken when the payload first comes this close to the goal (m).
SNAPSHOT_GOAL_DISTANCE = 0.3
SNAPSHOT_SIZE = (480, 640)  # height, width (px)
ROBOT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _color(i: int) -> str:
    return ROBOT_COLORS[i % len(ROBOT_COLORS)]


# --------------------------------------------------------------------------------------------
# One robot turning in place (Fig. 5 and 8)


@dataclass(frozen=True)
class TurnRun:
    """A turn-in-place run: heading of the MuJoCo robot under the discrete PID.

    Attributes:
        t: times (K + 1,) (s), from 0.
        theta: measured heading (K + 1,) (rad), starting at 0.
        theta_des: desired heading (K + 1,) (rad) held over the following control period.
        omega: PID output (K,) (rad/s) applied over each period.
        saturated: whether omega reached ``omega_max`` or a wheel its speed limit.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_des: np.ndarray
    omega: np.ndarray
    saturated: bool


def turn_scenario(base: Scenario | None = None) -> Scenario:
    """One robot at the origin facing +x, nothing near it: the payload sits in a far corner.

    Time steps come from ``base`` (so a scenario's physics and control period are used).
    """
    sim = base.sim.model_dump() if base is not None else {}
    return scenario_from_dict(
        {
            "name": "turn_in_place",
            "sim": {**sim, "time_limit": 1000.0},
            "robots": {"count": 1, "start": {"poses": [[0.0, 0.0, 0.0]]}},
            "payload": {"shape": "box", "size": [0.05, 0.05], "pose": [1.3, 0.7, 0.0]},
            "goal": {"position": [1.3, 0.7]},
            # One robot turning in place: no cage is needed.
            "controller": {"formation": {"require_cage": False}},
        },
        source="<turn in place>",
    )


def turn_in_place(
    scenario: Scenario,
    gains: PidConfig,
    target: float | Callable[[float], float],
    t_end: float,
    wheel_bias: float = 0.0,
    derivative_kick: bool = False,
) -> TurnRun:
    """Turn the one robot of ``scenario`` (see :func:`turn_scenario`) with the heading PID.

    Every control period: ``omega = heading_pid(theta_des, theta)``, forward speed 0, wheels
    ``unicycle_to_wheels(0, omega)`` saturated at the GRITSbot's 12.5 rad/s; the environment
    adds ``[-wheel_bias, +wheel_bias]`` (the scenario's ``disturbances.wheel_bias``) and the
    velocity servos clamp to their ctrlrange.

    Args:
        scenario: a one-robot scenario.
        gains: PID gains and limits (``omega_max``, ``integral_limit`` are kept).
        target: desired heading (rad), constant or a function of time.
        t_end: duration (s).
        wheel_bias: constant bias on the wheel commands (rad/s), a yaw-rate disturbance of
            ``2 r wheel_bias / l``.
        derivative_kick: True if the controller had been running with reference 0 before
            ``t = 0``, so its derivative sees the step (the seed's loop, numerator
            ``Kd s^2 + Kp s + Ki``); False for a fresh controller, as in the mission.
    """
    goal = target if callable(target) else (lambda _t, v=float(target): v)
    # The bias is the environment's own disturbance, applied to the wheel commands it gets.
    disturbed = scenario.disturbances.model_copy(update={"wheel_bias": (-wheel_bias, wheel_bias)})
    env = make_environment(scenario.model_copy(update={"disturbances": disturbed})).env
    ts = env.reset()
    dt = scenario.sim.substeps * scenario.sim.timestep
    state = pid.PidState.zeros(1)
    if derivative_kick:
        state = pid.PidState(integral=np.zeros(1), previous_error=np.zeros(1), started=True)
    steps = int(round(t_end / dt))
    t = np.empty(steps + 1)
    theta = np.empty(steps + 1)
    theta_des = np.empty(steps + 1)
    omega = np.empty(steps)
    saturated = False
    unwrap = 0.0
    for k in range(steps + 1):
        obs = ts.observation
        yaw = float(obs["robot_poses"][0, 2])
        # Unwrap the measured heading (targets stay within a few rad of the start).
        yaw_now = yaw + 2.0 * math.pi * round((unwrap - yaw) / (2.0 * math.pi))
        unwrap = yaw_now
        t[k] = float(obs["time"])
        theta[k] = yaw_now
        theta_des[k] = goal(t[k])
        if k == steps:
            break
        w, state = pid.heading_pid(np.array([theta_des[k]]), np.array([yaw]), state, gains, dt)
        omega[k] = w[0]
        wheels, exceeded = drive.saturate_wheels(
            drive.wheel_speeds(np.zeros(1), w, WHEEL_RADIUS, AXLE_LENGTH), MAX_WHEEL_SPEED
        )
        saturated |= bool(abs(w[0]) >= gains.omega_max * (1 - 1e-9) or exceeded[0])
        ts = env.step(wheels.reshape(-1))
    return TurnRun(t=t - t[0], theta=theta, theta_des=theta_des, omega=omega, saturated=saturated)


def linear_step_limit(gains: PidConfig, dt: float, derivative_kick: bool) -> float:
    """Largest heading step (rad) whose first PID output stays below ``omega_max``.

    The first output ``(Kp + Ki dt [+ Kd / dt]) A`` is the largest of a step response.
    """
    first = gains.kp + gains.ki * dt + (gains.kd / dt if derivative_kick else 0.0)
    return gains.omega_max / first if first > 0 else math.inf


def linear_step(gains: PidConfig, dt: float, derivative_kick: bool) -> float:
    """A round heading step (multiple of 0.05 rad, at most 0.5 rad) in the linear region."""
    limit = linear_step_limit(gains, dt, derivative_kick)
    return float(min(0.5, max(0.05, math.floor(limit / 0.05 - 1e-9) * 0.05)))


@dataclass(frozen=True)
class StepComparison:
    """A measured step response next to the analytic one it should follow."""

    label: str
    step: float  # rad
    derivative_on: pid.DerivativeOn
    run: TurnRun
    t_analytic: np.ndarray
    y_analytic: np.ndarray  # unit step response

    @property
    def measured(self) -> dict[str, float]:
        """Overshoot, settling and rise of the normalised measured heading, and its final value."""
        y = self.run.theta / self.step
        return {**pid.step_metrics(self.run.t, y, 1.0), "final_value": float(y[-1])}

    @property
    def analytic(self) -> dict[str, float]:
        m = pid.step_metrics(self.t_analytic, self.y_analytic, 1.0)
        return {**m, "final_value": float(self.y_analytic[-1])}


def step_comparisons(scenario: Scenario | None = None) -> list[StepComparison]:
    """Step responses of the heading loop on the MuJoCo robot, with their analytic twins.

    1. The seed's loop (derivative on the error, the step seen by the derivative) with a step
       small enough to stay linear; analytic: ``(Kd s^2 + Kp s + Ki) / ((1+Kd) s^2 + Kp s + Ki)``.
    2. The mission's loop (a fresh controller, whose first derivative is 0, so the derivative
       acts on the heading only), linear step; analytic: numerator ``Kp s + Ki``.
    3. The mission's loop with a :data:`LARGE_STEP` step, where omega saturates.
    """
    gains = scenario.controller.pid if scenario is not None else PidConfig()
    turn = turn_scenario(scenario)
    dt = turn.sim.substeps * turn.sim.timestep
    t = np.linspace(0.0, STEP_HORIZON, 4001)
    cases = (
        ("seed loop (derivative sees the step)", True, "error", None),
        ("mission loop (fresh controller)", False, "output", None),
        ("mission loop", False, "output", LARGE_STEP),
    )
    out = []
    for label, kick, derivative_on, step in cases:
        a = step if step is not None else linear_step(gains, dt, kick)
        run = turn_in_place(turn, gains, a, STEP_HORIZON, derivative_kick=kick)
        y = pid.analytic_step_response(gains, t, derivative_on)
        out.append(StepComparison(label, a, derivative_on, run, t, y))
    return out


@dataclass(frozen=True)
class BiasRun:
    """Fig. 8: heading under a constant wheel bias, with the PID and with ``Ki = 0``."""

    wheel_bias: float  # rad/s on each wheel
    yaw_rate_bias: float  # rad/s, the disturbance it makes
    pid_run: TurnRun
    p_run: TurnRun  # Ki = 0
    kp: float

    @staticmethod
    def residual(run: TurnRun, window: float = 1.0) -> float:
        """Mean heading error (rad) over the last ``window`` seconds."""
        late = run.t >= run.t[-1] - window
        return float(np.mean(run.theta_des[late] - run.theta[late]))


def bias_runs(scenario: Scenario | None = None, wheel_bias: float = WHEEL_BIAS) -> BiasRun:
    """The bias-rejection runs of Fig. 8 on the MuJoCo robot."""
    gains = scenario.controller.pid if scenario is not None else PidConfig()
    turn = turn_scenario(scenario)

    def target(t: float) -> float:
        value = BIAS_TARGETS[0][1]
        for since, v in BIAS_TARGETS:
            if t >= since - 1e-9:
                value = v
        return value

    with_i = turn_in_place(turn, gains, target, BIAS_HORIZON, wheel_bias=wheel_bias)
    without = turn_in_place(
        turn, gains.model_copy(update={"ki": 0.0}), target, BIAS_HORIZON, wheel_bias=wheel_bias
    )
    return BiasRun(
        wheel_bias=wheel_bias,
        yaw_rate_bias=2.0 * WHEEL_RADIUS * wheel_bias / AXLE_LENGTH,
        pid_run=with_i,
        p_run=without,
        kp=gains.kp,
    )


# --------------------------------------------------------------------------------------------
# One mission run (Fig. 6, 7, 10)


@dataclass
class MissionTrace:
    """What one mission run leaves for the figures: poses, modes, desired headings, states.

    Row 0 is the initial state (before the first control step); row ``k >= 1`` is the state
    after control step ``k``, whose decision (mode, desired heading) is in the same row.
    """

    scenario: Scenario
    model: mujoco.MjModel | None = None
    time: list[float] = field(default_factory=list)
    xy: list[np.ndarray] = field(default_factory=list)  # (N, 2) each
    yaw: list[np.ndarray] = field(default_factory=list)  # (N,)
    heading_desired: list[np.ndarray] = field(default_factory=list)  # (N,), NaN if none
    mode: list[Mode] = field(default_factory=list)
    payload: list[np.ndarray] = field(default_factory=list)  # (3,) x, y, yaw
    qpos: list[np.ndarray] = field(default_factory=list)
    qvel: list[np.ndarray] = field(default_factory=list)
    report: dict = field(default_factory=dict)
    _robot_q: np.ndarray | None = None
    _payload_q: int = 0

    def _index(self, model: mujoco.MjModel) -> None:
        def joint(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        n = self.scenario.robots.count
        roots = [joint(f"r{i}/root") for i in range(n)]
        self._robot_q = model.jnt_qposadr[roots][:, None] + np.arange(7)
        self._payload_q = int(model.jnt_qposadr[joint("payload/root")])

    def _append(
        self, t: float, qpos: np.ndarray, qvel: np.ndarray, mode: Mode, heading: np.ndarray
    ) -> None:
        q = qpos[self._robot_q]
        pq = qpos[self._payload_q : self._payload_q + 7]
        self.time.append(t)
        self.xy.append(q[:, :2].copy())
        self.yaw.append(quat_yaw(q[:, 3:7]))
        self.heading_desired.append(np.asarray(heading, dtype=float).copy())
        self.mode.append(mode)
        self.payload.append(np.array([pq[0], pq[1], float(quat_yaw(pq[3:7]))]))
        self.qpos.append(qpos.copy())
        self.qvel.append(qvel.copy())

    def __call__(self, physics: object, step: Step) -> None:
        """The ``on_step`` callback of :func:`run_mission`."""
        data = physics.data  # type: ignore[attr-defined]
        if self.model is None:
            model = physics.model.ptr  # type: ignore[attr-defined]
            self.model = model
            self._index(model)
            n = self.scenario.robots.count
            self._append(0.0, model.qpos0, np.zeros(model.nv), Mode.APPROACH, np.full(n, np.nan))
        self._append(float(data.time), data.qpos, data.qvel, step.mode, step.heading_desired)

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "time": np.array(self.time),
            "xy": np.array(self.xy),
            "yaw": np.array(self.yaw),
            "heading_desired": np.array(self.heading_desired),
            "mode": np.array([int(m) for m in self.mode]),
            "payload": np.array(self.payload),
        }

    def approach_rows(self) -> np.ndarray:
        """Rows of the approach mode (with the initial state)."""
        modes = np.array([int(m) for m in self.mode])
        return np.nonzero(modes == int(Mode.APPROACH))[0]

    def snapshot_rows(self) -> dict[str, int]:
        """Rows for Fig. 10: (a) the first formation step, (b) transport near the goal."""
        modes = np.array([int(m) for m in self.mode])
        goal = np.asarray(self.scenario.goal.position)
        dist = np.linalg.norm(np.array(self.payload)[:, :2] - goal, axis=1)
        rows: dict[str, int] = {}
        formation = np.nonzero(modes == int(Mode.FORMATION))[0]
        rows["formation"] = int(formation[0]) if formation.size else len(modes) // 3
        transport = np.nonzero(modes == int(Mode.TRANSPORT))[0]
        if transport.size:
            near = transport[dist[transport] <= SNAPSHOT_GOAL_DISTANCE]
            rows["transport"] = int(near[0]) if near.size else int(transport[-1])
        else:
            rows["transport"] = len(modes) - 1
        return rows


def mission_trace(scenario: Scenario) -> MissionTrace:
    """Run the mission once (no recording), collecting the trace for Fig. 6, 7 and 10."""
    trace = MissionTrace(scenario)
    result = run_mission(scenario, out_dir=None, record=False, on_step=trace)
    trace.report = result.report
    return trace


# --------------------------------------------------------------------------------------------
# Drawing helpers


def _payload_outline(scenario: Scenario, pose: np.ndarray) -> np.ndarray:
    """Footprint corners (M, 2) of the payload at ``pose`` [x, y, yaw]."""
    p = scenario.payload
    if p.shape == "hexagon":
        a = np.arange(6) * np.pi / 3
        local = p.circumradius * np.column_stack([np.cos(a), np.sin(a)])
    else:
        hx, hy = p.size  # type: ignore[misc]
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return local @ np.array([[c, s], [-s, c]]) + pose[:2]


def _draw_world(ax: Axes, scenario: Scenario, payload_pose: np.ndarray, ranges: bool) -> None:
    hx, hy = scenario.arena.half
    ax.add_patch(Rectangle((-hx, -hy), 2 * hx, 2 * hy, fill=False, ec="0.3", lw=1.0))
    r_range = scenario.controller.fields.obstacle_range
    for k, ob in enumerate(scenario.obstacles):
        ax.add_patch(Circle(ob.position, ob.radius, fc="0.55", ec="0.2", zorder=2))
        if ranges:
            ax.add_patch(
                Circle(
                    ob.position,
                    ob.radius + r_range,
                    fill=False,
                    ec="0.6",
                    ls=":",
                    lw=0.8,
                    label="obstacle sensing range" if k == 0 else None,
                )
            )
    ax.add_patch(
        Polygon(
            _payload_outline(scenario, payload_pose),
            closed=True,
            fc="#f0c08a",
            ec="#a0521d",
            lw=1.2,
            zorder=2,
            label="payload",
        )
    )
    g = scenario.goal
    ax.add_patch(Circle(g.position, g.tolerance, fc="#8fd18f", ec="green", zorder=1, label="goal"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _draw_robots(ax: Axes, xy: np.ndarray, yaw: np.ndarray, alpha: float = 1.0) -> None:
    for i, ((x, y), th) in enumerate(zip(xy, yaw, strict=True)):
        ax.add_patch(
            Circle((x, y), ROBOT_RADIUS, fc=_color(i), ec="k", lw=0.6, alpha=alpha, zorder=3)
        )
        ax.plot(
            [x, x + ROBOT_RADIUS * math.cos(th)],
            [y, y + ROBOT_RADIUS * math.sin(th)],
            color="w",
            lw=1.2,
            zorder=4,
        )


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    return path


# --------------------------------------------------------------------------------------------
# The figures


def fig5_step_response(comparisons: list[StepComparison], gains: PidConfig, path: Path) -> Path:
    fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    styles = (("k", "tab:blue"), ("0.45", "tab:orange"), (None, "tab:green"))
    for c, (analytic_color, measured_color) in zip(comparisons, styles, strict=True):
        m, a = c.measured, c.analytic
        if analytic_color is not None:
            numerator = "Kd s²+Kp s+Ki" if c.derivative_on == "error" else "Kp s+Ki"
            ax.plot(
                c.t_analytic,
                c.y_analytic,
                color=analytic_color,
                ls="-" if c.derivative_on == "error" else "--",
                lw=1.6,
                label=f"analytic, num. {numerator}: OS {a['overshoot_pct']:.1f} %, "
                f"Ts {a['settling_time_s']:.2f} s",
            )
        sat = ", ω saturated" if c.run.saturated else ""
        ax.plot(
            c.run.t,
            c.run.theta / c.step,
            color=measured_color,
            ls=":" if c.run.saturated else "-",
            marker="." if not c.run.saturated else None,
            ms=3,
            lw=1.2,
            label=f"MuJoCo, {c.label}, step {c.step:g} rad{sat}: "
            f"OS {m['overshoot_pct']:.1f} %, Ts {m['settling_time_s']:.2f} s",
        )
    ax.axhspan(0.98, 1.02, color="0.85", zorder=0, label="±2 % band")
    ax.axhline(1.0, color="0.5", lw=0.6)
    ax.set_xlim(0, 3.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("heading / step")
    ax.legend(
        loc="lower right",
        fontsize=7.5,
        title="OS: overshoot, Ts: 2 % settling time",
        title_fontsize=7.5,
    )
    ax.set_title(
        "Fig. 5 (seed): heading-loop step response, analytic vs measured on a MuJoCo robot "
        f"turning in place\nKp = {gains.kp:g}, Ki = {gains.ki:g}, Kd = {gains.kd:g}; "
        f"|ω| ≤ {gains.omega_max:g} rad/s, wheels ≤ {MAX_WHEEL_SPEED:g} rad/s; "
        "seed: overshoot 11 %, settling < 2 s",
        fontsize=10,
    )
    return _save(fig, path)


def fig8_bias_rejection(bias: BiasRun, path: Path) -> Path:
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1.2))
    r_pid, r_p = bias.pid_run, bias.p_run
    top.step(
        r_pid.t, r_pid.theta_des, where="post", color="k", ls="--", lw=1.2, label="desired heading"
    )
    top.plot(r_pid.t, r_pid.theta, color="tab:blue", lw=1.5, label="actual, PID (seed gains)")
    top.plot(r_p.t, r_p.theta, color="tab:red", lw=1.3, label="actual, Ki = 0 (PD)")
    top.set_ylabel("heading (rad)")
    top.legend(loc="lower right", fontsize=8)
    e_pid = r_pid.theta_des - r_pid.theta
    e_p = r_p.theta_des - r_p.theta
    bottom.plot(
        r_pid.t,
        e_pid,
        color="tab:blue",
        lw=1.3,
        label=f"PID: residual {BiasRun.residual(r_pid):+.1e} rad",
    )
    bottom.plot(
        r_p.t,
        e_p,
        color="tab:red",
        lw=1.3,
        label=f"Ki = 0: residual {BiasRun.residual(r_p):+.3f} rad",
    )
    bottom.axhline(
        -bias.yaw_rate_bias / bias.kp,
        color="tab:red",
        ls=":",
        lw=1.0,
        label=f"-d/Kp = {-bias.yaw_rate_bias / bias.kp:+.3f} rad (predicted)",
    )
    bottom.axhline(0.0, color="0.5", lw=0.6)
    bottom.set_ylim(-0.3, 0.3)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("θ_des − θ (rad)")
    bottom.legend(loc="upper right", fontsize=7.5, ncols=3)
    top.set_title(
        "Fig. 8 (seed): heading with a constant input bias, MuJoCo robot turning in place\n"
        f"bias +{bias.wheel_bias:g} rad/s right wheel, -{bias.wheel_bias:g} rad/s left: "
        f"yaw-rate disturbance d = {bias.yaw_rate_bias:.3f} rad/s",
        fontsize=10,
    )
    return _save(fig, path)


def fig6_approach_trajectories(trace: MissionTrace, path: Path) -> Path:
    sc = trace.scenario
    data = trace.arrays()
    rows = trace.approach_rows()
    xy = data["xy"][rows]
    payload0 = data["payload"][0]
    n = sc.robots.count
    ring = potential_fields.slot_positions(payload0[:2], float(payload0[2]), n, cage_radius(sc))
    slots = ring[potential_fields.assign_slots(xy[0], ring)]
    fig = Figure(figsize=(8.5, 5.6), layout="constrained")
    ax = fig.add_subplot()
    _draw_world(ax, sc, payload0, ranges=True)
    for i in range(n):
        c = _color(i)
        ax.plot(xy[:, i, 0], xy[:, i, 1], color=c, lw=1.4, label=f"robot {i + 1}")
        ax.plot(*xy[0, i], "o", color=c, mec="k", ms=6)
        ax.plot(*xy[-1, i], "s", color=c, mec="k", ms=6)
        ax.add_patch(Circle(slots[i], ROBOT_RADIUS, fill=False, ec=c, ls="--", lw=0.8))
        ax.plot(*slots[i], "x", color=c, ms=6)
    ax.plot([], [], "o", color="0.6", mec="k", label="start")
    ax.plot([], [], "s", color="0.6", mec="k", label="end of approach")
    ax.plot([], [], "x", color="0.3", label="slot (dashed: robot footprint)")
    hx, hy = sc.arena.half
    ax.set_xlim(-hx, hx)
    ax.set_ylim(-hy, hy)
    ax.legend(loc="upper right", fontsize=7.5, ncols=2)
    t_end = data["time"][rows[-1]]
    ax.set_title(
        f"Fig. 6 (seed): robot trajectories in approach mode, MuJoCo, scenario '{sc.name}' "
        f"(approach took {t_end:.1f} s)",
        fontsize=10,
    )
    return _save(fig, path)


def fig7_headings(trace: MissionTrace, path: Path) -> Path:
    sc = trace.scenario
    data = trace.arrays()
    rows = trace.approach_rows()[1:]  # row 0 has no decision
    t = data["time"][rows]
    actual = np.unwrap(data["yaw"][rows], axis=0)
    # Desired headings are atan2 angles: put each within pi of the unwrapped actual heading.
    desired = actual + pid.wrap_angle(data["heading_desired"][rows] - actual)
    n = sc.robots.count
    cols = 2 if n > 1 else 1
    nrows = math.ceil(n / cols)
    fig = Figure(figsize=(8.5, 1.9 * nrows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, cols, sharex=True, squeeze=False)).reshape(-1)
    for i in range(n):
        ax = axes[i]
        ax.plot(t, desired[:, i], color="k", ls="--", lw=1.0, label="desired")
        ax.plot(t, actual[:, i], color=_color(i), lw=1.4, label="actual")
        ax.set_ylabel("heading (rad)", fontsize=8)
        ax.set_title(f"robot {i + 1}", fontsize=9)
        ax.tick_params(labelsize=8)
        if i == 0:
            ax.legend(fontsize=7.5, loc="best")
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[-cols:]:
        ax.set_xlabel("time (s)")
    fig.suptitle(
        "Fig. 7 (seed): desired vs actual heading of each robot in approach mode (MuJoCo, "
        f"'{sc.name}')",
        fontsize=10,
    )
    return _save(fig, path)


def render_states(
    model: mujoco.MjModel,
    states: list[tuple[np.ndarray, np.ndarray]],
    lookats: list[np.ndarray],
    size: tuple[int, int] = SNAPSHOT_SIZE,
) -> list[np.ndarray]:
    """Offscreen RGB images (H, W, 3) of the states ``(qpos, qvel)``, oblique camera.

    Shadows and reflections are off (software rendering). Raises whatever the GL backend
    raises when offscreen rendering is unavailable.
    """
    data = mujoco.MjData(model)
    option = mujoco.MjvOption()
    option.geomgroup[:4] = 1  # world, goal marker, robot visuals, chassis (collision group 3)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance = 1.5
    camera.elevation = -60.0
    camera.azimuth = 90.0
    images = []
    with mujoco.Renderer(model, height=size[0], width=size[1]) as renderer:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        for (qpos, qvel), lookat in zip(states, lookats, strict=True):
            # A separate MjData that only displays states recorded during the run; nothing
            # is simulated from here.
            data.qpos[:] = qpos
            data.qvel[:] = qvel
            mujoco.mj_forward(model, data)
            camera.lookat[:] = [lookat[0], lookat[1], 0.0]
            renderer.update_scene(data, camera, option)
            images.append(renderer.render().copy())
    return images


def fig10_snapshots(trace: MissionTrace, path: Path) -> tuple[Path, str | None]:
    """Snapshots of formation and transport; returns the path and the rendering error if any."""
    sc = trace.scenario
    data = trace.arrays()
    rows = trace.snapshot_rows()
    goal = np.asarray(sc.goal.position)
    chosen = [
        ("(a) forming the cage (formation mode)", rows["formation"]),
        ("(b) transport, approaching the goal", rows["transport"]),
    ]
    lookats = []
    for _, r in chosen:
        centre = data["payload"][r][:2]
        lookats.append(centre if r == rows["formation"] else 0.5 * (centre + goal))
    error = None
    images = None
    try:
        if trace.model is None:
            raise RuntimeError("no model recorded")
        states = [(trace.qpos[r], trace.qvel[r]) for _, r in chosen]
        images = render_states(trace.model, states, lookats)
    except Exception as exc:  # any GL failure means "draw it instead"
        error = f"{type(exc).__name__}: {exc}".splitlines()[0][:90]
    fig = Figure(figsize=(10.0, 4.3), layout="constrained")
    axes = fig.subplots(1, 2)
    for k, (ax, (label, r)) in enumerate(zip(axes, chosen, strict=True)):
        t = data["time"][r]
        dist = float(np.linalg.norm(data["payload"][r][:2] - goal))
        mode = Mode(int(data["mode"][r])).label
        if images is not None:
            ax.imshow(images[k])
            ax.set_axis_off()
        else:
            _draw_world(ax, sc, data["payload"][r], ranges=False)
            _draw_robots(ax, data["xy"][r], data["yaw"][r])
            path_xy = data["payload"][: r + 1, :2]
            ax.plot(path_xy[:, 0], path_xy[:, 1], color="#a0521d", lw=0.8, ls=":")
            ax.set_xlim(lookats[k][0] - 0.6, lookats[k][0] + 0.6)
            ax.set_ylim(lookats[k][1] - 0.45, lookats[k][1] + 0.45)
        ax.set_title(
            f"{label}\nt = {t:.1f} s, mode {mode}, payload {dist:.2f} m from goal", fontsize=9
        )
    how = (
        "offscreen MuJoCo render (EGL)"
        if error is None
        else f"offscreen rendering unavailable ({error}); drawn from recorded poses"
    )
    fig.suptitle(
        f"Fig. 10 (seed): snapshots of the mission in MuJoCo, '{sc.name}': {how}", fontsize=10
    )
    return _save(fig, path), error


FIGURE_NAMES = (
    "fig5_step_response.png",
    "fig6_approach_trajectories.png",
    "fig7_headings.png",
    "fig8_bias_rejection.png",
    "fig10_snapshots.png",
)


def write_figures(
    out_dir: str | Path,
    scenario_path: str | Path = DEFAULT_SCENARIO,
    verbose: bool = False,
) -> list[Path]:
    """Write Fig. 5, 6, 7, 8 and 10 of the seed as PNGs into ``out_dir``; return the paths.

    The heading-loop figures (5, 8) use the scenario's PID gains and time steps on a one-robot
    scene; Fig. 6, 7 and 10 come from one run of the scenario's mission.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(scenario_path)
    wall0 = time.perf_counter()
    gains = scenario.controller.pid
    paths = [fig5_step_response(step_comparisons(scenario), gains, out / FIGURE_NAMES[0])]
    trace = mission_trace(scenario)
    paths.append(fig6_approach_trajectories(trace, out / FIGURE_NAMES[1]))
    paths.append(fig7_headings(trace, out / FIGURE_NAMES[2]))
    paths.append(fig8_bias_rejection(bias_runs(scenario), out / FIGURE_NAMES[3]))
    snapshot, error = fig10_snapshots(trace, out / FIGURE_NAMES[4])
    paths.append(snapshot)
    if error is not None:
        warnings.warn(
            f"fig10: offscreen rendering unavailable, drawn from the poses ({error})", stacklevel=2
        )
    if verbose:
        print(
            f"mission: {trace.report.get('result')} at {trace.report.get('sim_time_s')} s; "
            f"figures in {time.perf_counter() - wall0:.1f} s"
        )
    return paths
