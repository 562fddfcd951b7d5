"""The run report: the Robotarium's end-of-run checks (seed Figure 9) and the mission's numbers.

Every count is the number of control steps at which the thing happened. "Too close" and
"outside boundaries" are the Robotarium's definitions (shared/reference/robotarium.md):
centres offset 0.025 m along the heading closer than 0.135 m; a centre outside the arena.
"Actuator limit" counts steps at which a staged wheel command (the action sent to the
motors) exceeded 12.5 rad/s, as the Robotarium checks what is staged before it clips. The
seed policy scales its own wheel commands to the limit (keeping their ratio); how often it had
to is ``wheel_saturated_steps``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mrt_mujoco.environment import Contacts
from mrt_mujoco.scenario import MAX_WHEEL_SPEED, ROBOT_RADIUS, Scenario
from mrt_mujoco.supervisor import Mode

TOO_CLOSE_OFFSET = 0.025
TOO_CLOSE_DISTANCE = 0.135
# A command exactly at the limit is not over it (rounding of the ratio-keeping scaling).
STAGED_LIMIT = MAX_WHEEL_SPEED * (1 + 1e-9)
COUNT_KEYS = (
    "robots_too_close",
    "outside_boundaries",
    "actuator_limit",
    "robot_robot_contacts",
    "robot_obstacle_contacts",
    "payload_obstacle_contacts",
)


def payload_caged(robot_xy: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` lies inside the convex hull of ``robot_xy``.

    A point is inside the hull of a planar set exactly when no half-plane through it holds
    every point, i.e. when the largest angular gap between the points, seen from it, is below
    pi.
    """
    rel = robot_xy - point
    angles = np.sort(np.arctan2(rel[:, 1], rel[:, 0]))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    return bool(np.max(gaps) < np.pi)


@dataclass
class Monitor:
    """Accumulates the report's counts and extremes, one control step at a time."""

    scenario: Scenario
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNT_KEYS, 0))
    phase_steps: dict[Mode, int] = field(default_factory=dict)
    min_robot_robot: float = float("inf")
    min_robot_obstacle: float = float("inf")
    max_formation_error: float = 0.0
    caged_steps: int = 0
    saturated_steps: int = 0
    transport_steps: int = 0
    path_length: float = 0.0
    _last_payload: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = self.scenario.robots.count
        self._pairs = np.triu_indices(n, 1)
        self._obstacles = np.array(
            [[*o.position, o.radius] for o in self.scenario.obstacles]
        ).reshape(-1, 3)
        self._half = np.array(self.scenario.arena.half)

    def update(
        self,
        robot_poses: np.ndarray,
        payload_xy: np.ndarray,
        mode: Mode,
        formation_error: float,
        action: np.ndarray,
        saturated: bool,
        contacts: Contacts,
    ) -> None:
        xy, th = robot_poses[:, :2], robot_poses[:, 2]
        i, j = self._pairs
        if i.size:
            ahead = xy + TOO_CLOSE_OFFSET * np.column_stack([np.cos(th), np.sin(th)])
            close = np.linalg.norm(ahead[i] - ahead[j], axis=1)
            self.counts["robots_too_close"] += int(np.any(close < TOO_CLOSE_DISTANCE))
            centre = np.linalg.norm(xy[i] - xy[j], axis=1)
            self.min_robot_robot = min(self.min_robot_robot, float(centre.min()))
        self.counts["outside_boundaries"] += int(np.any(np.abs(xy) > self._half))
        self.counts["actuator_limit"] += int(np.any(np.abs(action) > STAGED_LIMIT))
        self.saturated_steps += int(saturated)
        self.counts["robot_robot_contacts"] += int(contacts.robot_robot)
        self.counts["robot_obstacle_contacts"] += int(contacts.robot_obstacle)
        self.counts["payload_obstacle_contacts"] += int(contacts.payload_obstacle)
        if len(self._obstacles):
            gap = (
                np.linalg.norm(xy[:, None, :] - self._obstacles[None, :, :2], axis=2)
                - self._obstacles[None, :, 2]
                - ROBOT_RADIUS
            )
            self.min_robot_obstacle = min(self.min_robot_obstacle, float(gap.min()))
        self.phase_steps[mode] = self.phase_steps.get(mode, 0) + 1
        if mode is Mode.TRANSPORT:
            self.transport_steps += 1
            self.caged_steps += int(payload_caged(xy, payload_xy))
            self.max_formation_error = max(self.max_formation_error, formation_error)
        if self._last_payload is not None:
            self.path_length += float(np.linalg.norm(payload_xy - self._last_payload))
        self._last_payload = payload_xy.copy()

    def summary(self, dt: float) -> dict:
        """The report's measured fields (without the run's identity and timing)."""

        def phase(mode: Mode) -> float:
            return round(self.phase_steps.get(mode, 0) * dt, 3)

        return {
            "payload_path_length_m": round(self.path_length, 4),
            "phase_times_s": {
                "approach": phase(Mode.APPROACH),
                "formation": phase(Mode.FORMATION),
                "transport": phase(Mode.TRANSPORT),
            },
            "counts": dict(self.counts),
            "wheel_saturated_steps": self.saturated_steps,
            "min_robot_robot_distance_m": _finite_or_none(self.min_robot_robot),
            "min_robot_obstacle_distance_m": _finite_or_none(self.min_robot_obstacle),
            "max_formation_error_m": round(self.max_formation_error, 4),
            "caged_fraction": (
                round(self.caged_steps / self.transport_steps, 4) if self.transport_steps else 0.0
            ),
        }


def _finite_or_none(x: float) -> float | None:
    return round(x, 4) if np.isfinite(x) else None


def robotarium_summary(report: dict) -> str:
    """The end-of-run text in the Robotarium's words (seed Figure 9), plus the mission's."""
    c = report["counts"]
    lines = [
        f"Simulated {report['sim_time_s']:.2f} s in {report['wall_time_s']:.2f} s of wall time "
        f"({report['realtime_factor']:.1f}x real time).",
        "",
        "Error count for current simulation:",
        f"  {c['robots_too_close']} time steps where robots were too close (potential collision)",
        f"  {c['outside_boundaries']} time steps where robots were outside boundaries",
        f"  {c['actuator_limit']} staged velocity commands exceeded actuator limits",
        f"  {c['robot_robot_contacts']} steps with robot-robot contact, "
        f"{c['robot_obstacle_contacts']} robot-obstacle, "
        f"{c['payload_obstacle_contacts']} payload-obstacle",
    ]
    if c["robots_too_close"] or c["outside_boundaries"] or c["actuator_limit"]:
        lines.append("Errors in your simulation: fix them before running on the testbed.")
    else:
        lines.append("No errors in your simulation! Acceptance of experiment likely.")
    phases = report["phase_times_s"]
    lines += [
        "",
        f"Phases: approach {phases['approach']:.1f} s, formation {phases['formation']:.1f} s, "
        f"transport {phases['transport']:.1f} s; caged {100 * report['caged_fraction']:.0f} % "
        f"of transport",
        f"Payload: {report['payload_final_error_m']:.3f} m from the goal after "
        f"{report['payload_path_length_m']:.2f} m of travel",
        "Result: " + ("DELIVERED" if report["success"] else f"FAILED ({report.get('reason', '')})"),
    ]
    return "\n".join(lines)
