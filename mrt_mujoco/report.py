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
from mrt_mujoco.vectors import norms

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
    """Collects what the report needs at every control step; the numbers are computed in bulk.

    ``update`` only buffers (a few microseconds a step); :meth:`summary` evaluates the counts
    and extremes over the whole run with array operations.
    """

    scenario: Scenario
    _poses: list[np.ndarray] = field(default_factory=list)
    _payload: list[np.ndarray] = field(default_factory=list)
    _modes: list[int] = field(default_factory=list)
    _formation_error: list[float] = field(default_factory=list)
    _flags: list[tuple[bool, bool, bool, bool, bool, bool]] = field(default_factory=list)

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
        self._poses.append(robot_poses.copy())
        self._payload.append(payload_xy.copy())
        self._modes.append(int(mode))
        self._formation_error.append(formation_error)
        self._flags.append(
            (
                bool(np.abs(action).max() > STAGED_LIMIT),
                saturated,
                contacts.robot_robot,
                contacts.robot_obstacle,
                contacts.payload_obstacle,
                contacts.robot_payload,
            )
        )

    @property
    def steps(self) -> int:
        return len(self._modes)

    def summary(self, dt: float) -> dict:
        """The report's measured fields (without the run's identity and timing)."""
        sc = self.scenario
        n = sc.robots.count
        if not self._modes:
            poses = np.zeros((0, n, 3))
            payload = np.zeros((0, 2))
        else:
            poses = np.stack(self._poses)
            payload = np.stack(self._payload)
        modes = np.array(self._modes, dtype=int)
        flags = np.array(self._flags, dtype=bool).reshape(-1, 6)
        xy, th = poses[..., :2], poses[..., 2]
        i, j = np.triu_indices(n, 1)
        ahead = xy + TOO_CLOSE_OFFSET * np.stack([np.cos(th), np.sin(th)], axis=-1)
        too_close = (norms(ahead[:, i] - ahead[:, j]) < TOO_CLOSE_DISTANCE).any(axis=1)
        centre = norms(xy[:, i] - xy[:, j])
        outside = (np.abs(xy) > np.array(sc.arena.half)).any(axis=(1, 2))
        obstacles = np.array([[*o.position, o.radius] for o in sc.obstacles]).reshape(-1, 3)
        clearance = (
            norms(xy[:, :, None, :] - obstacles[None, None, :, :2]) - obstacles[:, 2] - ROBOT_RADIUS
        )
        transport = modes == Mode.TRANSPORT
        caged = [payload_caged(xy[k], payload[k]) for k in np.nonzero(transport)[0]]
        counts = {
            "robots_too_close": int(too_close.sum()),
            "outside_boundaries": int(outside.sum()),
            "actuator_limit": int(flags[:, 0].sum()),
            "robot_robot_contacts": int(flags[:, 2].sum()),
            "robot_obstacle_contacts": int(flags[:, 3].sum()),
            "payload_obstacle_contacts": int(flags[:, 4].sum()),
        }

        def phase(mode: Mode) -> float:
            return round(int((modes == mode).sum()) * dt, 3)

        formation_error = np.array(self._formation_error)
        return {
            "payload_path_length_m": round(float(norms(np.diff(payload, axis=0)).sum()), 4),
            "phase_times_s": {
                "approach": phase(Mode.APPROACH),
                "formation": phase(Mode.FORMATION),
                "transport": phase(Mode.TRANSPORT),
            },
            "counts": counts,
            "wheel_saturated_steps": int(flags[:, 1].sum()),
            "robot_payload_contact_steps": int(flags[:, 5].sum()),
            "min_robot_robot_distance_m": _min_or_none(centre),
            "min_robot_obstacle_distance_m": _min_or_none(clearance),
            "max_formation_error_m": (
                round(float(np.nanmax(formation_error[transport])), 4) if transport.any() else 0.0
            ),
            "caged_fraction": round(float(np.mean(caged)), 4) if caged else 0.0,
        }


def _min_or_none(x: np.ndarray) -> float | None:
    return round(float(x.min()), 4) if x.size else None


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
