"""The seed report's scripted controller as a policy: observation in, wheel speeds out.

Approach (eq. 1-8 potential fields, heading PID), Formation (eq. 9) and Transport (eq. 9 plus
the transport term of section II), switched by the supervisor, each followed by the
barrier-certificate safety filter and the unicycle-to-wheel mapping. Any other policy with the
same call signature (for example a learned one) can replace it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mrt_mujoco import drive, formation, local_minima, pid, potential_fields, supervisor
from mrt_mujoco.safety_filter import SafetyFilter
from mrt_mujoco.scenario import (
    AXLE_LENGTH,
    MAX_WHEEL_SPEED,
    ROBOT_RADIUS,
    WHEEL_RADIUS,
    Scenario,
)
from mrt_mujoco.supervisor import Measures, Mode
from mrt_mujoco.vectors import norms

# How near its staging point (m) a robot must come before it closes in on its slot.
STAGING_TOLERANCE = 0.05


def cage_radius(scenario: Scenario) -> float:
    """Radius of the ring of robot centres around the payload: touching, plus a small gap."""
    return scenario.payload.circumradius + ROBOT_RADIUS + scenario.controller.formation.cage_gap


@dataclass(frozen=True)
class Step:
    """What the policy decided at one control step (for the recorder and the report)."""

    mode: Mode
    measures: Measures
    heading_desired: np.ndarray  # (N,) rad; NaN where a robot has no desired heading
    wheel_speeds: np.ndarray  # (N, 2) commanded [left, right], rad/s
    saturated: bool  # some robot asked for more than its wheels can do, and was scaled down
    filter_active: bool  # the safety filter changed the nominal velocities


class SeedPolicy:
    """The scripted controller of the seed report, with the supervisor inside."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        c = scenario.controller
        self._c = c
        self.n = scenario.robots.count
        self._radius = cage_radius(scenario)
        self._staging_radius = (
            scenario.payload.circumradius
            + ROBOT_RADIUS
            + c.fields.payload_range
            + STAGING_TOLERANCE
        )
        self._obstacle_xy = np.array([o.position for o in scenario.obstacles]).reshape(-1, 2)
        self._obstacle_r = np.array([o.radius for o in scenario.obstacles])
        self._goal = np.asarray(scenario.goal.position, dtype=float)
        self._dt = scenario.sim.substeps * scenario.sim.timestep
        self._filter = (
            SafetyFilter(
                n_robots=self.n,
                hull_radius=ROBOT_RADIUS + c.drive.projection_distance,
                obstacle_centers=self._obstacle_xy,
                obstacle_radii=self._obstacle_r,
                arena_half=scenario.arena.half,
                config=c.safety,
                v_max=c.drive.v_max,
            )
            if c.safety.enabled
            else None
        )
        self.reset()

    def reset(self) -> None:
        self.state = supervisor.start()
        self.active = np.ones(self.n, dtype=bool)
        self._pid = pid.PidState.zeros(self.n)
        self._slot_of: np.ndarray | None = None  # ring index of each robot, -1 if inactive
        self._adjacency = np.zeros((self.n, self.n), dtype=bool)
        self._desired = np.zeros((self.n, self.n))
        self._pairs = formation.edges(self._adjacency)
        self._holding = np.zeros(self.n, dtype=bool)
        self._closing = np.zeros(self.n, dtype=bool)
        self._reached_staging = np.zeros(self.n, dtype=bool)
        self._progress: local_minima.ProgressState | None = None
        self.escaping = np.zeros(self.n, dtype=bool)
        self.failed: list[int] = []
        self.last: Step | None = None
        if self._filter is not None:
            self._filter.pin(~self.active)

    @property
    def mode(self) -> Mode:
        return self.state.mode

    def slots(self, xy: np.ndarray) -> np.ndarray:
        """Each robot's slot (N, 2); an inactive robot's own position.

        The ring is laid around the payload where it was when the slots were assigned, and
        stays there: were it to follow the payload, a robot that bumps the payload would move
        every slot, and the robots chasing their slots could shove it across the arena.
        """
        if self._slot_of is None:
            raise RuntimeError("slots are assigned on the first call")
        out = xy.copy()
        out[self.active] = self._ring_xy[self._slot_of[self.active]]
        return out

    def _assign(self, xy: np.ndarray, payload: np.ndarray) -> None:
        """Assign the active robots to the ring's slots and set the formation's graph."""
        act = np.nonzero(self.active)[0]
        self._ring_centre = payload[:2].copy()
        self._ring_xy = ring = potential_fields.slot_positions(
            payload[:2], float(payload[2]), act.size, self._radius
        )
        self._slot_of = np.full(self.n, -1)
        # Robots take slots by minimum total distance, not by index.
        self._slot_of[act] = potential_fields.assign_slots(xy[act], ring)
        # The graph is defined on the ring's order (a rigid graph's edges follow the polygon).
        g = formation.graph(self._c.formation.graph, act.size)
        k = self._slot_of[act]
        self._adjacency = np.zeros((self.n, self.n), dtype=bool)
        self._adjacency[np.ix_(act, act)] = g[np.ix_(k, k)]
        self._desired = np.zeros((self.n, self.n))
        self._desired[np.ix_(act, act)] = formation.distance_matrix(ring[k])
        self._pairs = formation.edges(self._adjacency)

    def _robots_failed(
        self, active: np.ndarray, xy: np.ndarray, payload: np.ndarray, time: float
    ) -> None:
        """Carry on without the robots that stopped working (they stay where they stopped).

        Before the cage is formed the working robots are given a new ring with one slot each.
        Once it is formed they keep their slots and the failed robots' edges are dropped from
        the formation, so the others carry on with the payload; the safety filter treats the
        failed robots as fixed obstacles.
        """
        newly = np.nonzero(self.active & ~active)[0]
        self.failed += [int(i) for i in newly]
        self.active = active.copy()
        if self._filter is not None:
            self._filter.pin(~active)
        n_active = int(active.sum())
        what = f"robot {', '.join(map(str, newly))} failed at {time:.1f} s"
        if n_active == 0:
            self.state = supervisor.fail(self.state, time, f"{what}: no robot left")
            return
        if self.state.mode is Mode.APPROACH:
            self._assign(xy, payload)
            self._pid = pid.PidState.zeros(self.n)
            self._holding[:] = False
            self._progress = None
            self.state = supervisor.reform(
                self.state, time, f"{what}; {n_active} robots take a new ring of slots"
            )
            return
        keep = np.ix_(active, active)
        adjacency = np.zeros_like(self._adjacency)
        adjacency[keep] = self._adjacency[keep]
        self._adjacency = adjacency
        self._pairs = formation.edges(adjacency)
        self.state = supervisor.SupervisorState(
            self.state.mode, self.state.entered, f"{what}; {n_active} robots carry on"
        )

    def __call__(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        poses = obs["robot_poses"]
        xy, theta = poses[:, :2], poses[:, 2]
        payload = obs["payload_pose"]
        time = float(obs["time"])
        if self._slot_of is None:
            self._assign(xy, payload)
        active = obs.get("robot_active")
        if active is not None and not np.array_equal(active, self.active):
            self._robots_failed(np.asarray(active, dtype=bool), xy, payload, time)
        slots = self.slots(xy)
        # Each measure is taken only in the mode whose switch looks at it (NaN otherwise).
        before = self.state.mode
        shaping = before in (Mode.FORMATION, Mode.TRANSPORT)
        measures = Measures(
            time=time,
            max_slot_error=(
                float(np.max(norms(xy - slots))) if before is Mode.APPROACH else math.nan
            ),
            formation_error=(
                formation.formation_error(xy, self._adjacency, self._desired, self._pairs)
                if shaping
                else math.nan
            ),
            payload_error=float(math.dist(payload[:2], self._goal)),
            payload_speed=float(math.hypot(*obs["payload_velocity"][:2])),
        )
        self.state = supervisor.advance(
            self.state, measures, self._c.supervisor, self.scenario.goal.tolerance
        )
        mode = self.state.mode
        d = self._c.drive.projection_distance
        v = w = None
        if mode is Mode.APPROACH:
            v, w, heading = self._approach(xy, theta, slots, payload, measures.time)
            u = drive.unicycle_to_si(v, w, theta, d)
        elif mode in (Mode.FORMATION, Mode.TRANSPORT):
            u = formation.formation_velocity(
                xy, self._adjacency, self._desired, self._c.formation.gain, self._c.formation.v_max
            )
            if mode is Mode.TRANSPORT:
                # The transport term drives the payload, the thing to deliver, to the goal;
                # the formation carries it along (see formation.transport_velocity).
                u = u + formation.transport_velocity(
                    payload[:2],
                    self._goal,
                    self._c.formation.transport_gain,
                    self._c.formation.transport_speed,
                )
            heading = np.where(norms(u) > 1e-4, np.arctan2(u[:, 1], u[:, 0]), np.nan)
        else:
            u = np.zeros((self.n, 2))
            heading = np.full(self.n, np.nan)
        if not self.active.all():
            u = np.where(self.active[:, None], u, 0.0)
            heading = np.where(self.active, heading, np.nan)
            v = w = None
        changed = False
        if self._filter is not None:
            safe = self._filter.filter(drive.lookahead_points(xy, theta, d), u, self._dt)
            changed = self._filter.last_active or not np.array_equal(safe, u)
            u = safe
        if v is None or changed:
            v, w = drive.si_to_unicycle(u, theta, d)
        wheels, exceeded = drive.saturate_wheels(
            drive.wheel_speeds(v, w, WHEEL_RADIUS, AXLE_LENGTH), MAX_WHEEL_SPEED
        )
        self.last = Step(mode, measures, heading, wheels, bool(np.any(exceeded)), changed)
        return wheels.reshape(-1)

    def _approach(
        self,
        xy: np.ndarray,
        theta: np.ndarray,
        slots: np.ndarray,
        payload: np.ndarray,
        time: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Potential fields (eq. 1-8) and the heading PID; arrived robots hold still.

        A slot touches the payload, so it lies inside the payload border's sensing range, where
        the border's push would hold the robot off its slot. Each robot therefore first goes
        to a staging point on the same ray just outside that range, with the border field on
        (it keeps robots from cutting through the payload on their way round); from there it
        closes in radially on its slot with the border field off. A robot already on its slot's
        ray, outside the ring, closes in straight away (its staging point may be blocked, and
        the straight line to the slot does not cross the payload).
        """
        c = self._c
        rel = slots - self._ring_centre
        staging = slots + rel * (self._staging_radius / self._radius - 1.0)
        ray = rel / self._radius
        offset = xy - self._ring_centre
        along = np.einsum("nd,nd->n", offset, ray)
        across = np.abs(offset[:, 0] * ray[:, 1] - offset[:, 1] * ray[:, 0])
        on_ray = (along > self._radius) & (across < STAGING_TOLERANCE)
        was_closing = self._closing
        self._reached_staging |= norms(xy - staging) < STAGING_TOLERANCE
        self._closing = self._reached_staging | on_ray
        target = np.where(self._closing[:, None], slots, staging)
        force = potential_fields.approach_force(
            xy,
            target,
            self._obstacle_xy,
            self._obstacle_r,
            payload[:2],
            self.scenario.payload.circumradius,
            ROBOT_RADIUS,
            c.fields,
            payload_border=np.where(self._closing, 0.0, 1.0),
        )
        repulsion = force - potential_fields.attractive_force(xy, target, c.fields.k_attract)
        force = force + self._escape(xy, target, repulsion, time, self._closing & ~was_closing)
        heading = np.arctan2(force[:, 1], force[:, 0])
        omega, self._pid = pid.heading_pid(heading, theta, self._pid, c.pid, self._dt)
        error = pid.wrap_angle(heading - theta)
        v = pid.forward_speed(norms(force), error, c.drive)
        # Hysteresis: arrive at half the slot tolerance, resume beyond the full tolerance.
        dist = norms(xy - slots)
        tol = c.supervisor.slot_tolerance
        self._holding = np.where(self._holding, dist < tol, dist < tol / 2)
        if np.any(self._holding):
            v = np.where(self._holding, 0.0, v)
            omega = np.where(self._holding, 0.0, omega)
            self._pid = pid.PidState(
                integral=np.where(self._holding, 0.0, self._pid.integral),
                previous_error=self._pid.previous_error,
                started=self._pid.started,
            )
        return v, omega, heading

    def _escape(
        self,
        xy: np.ndarray,
        target: np.ndarray,
        repulsion: np.ndarray,
        time: float,
        retargeted: np.ndarray,
    ) -> np.ndarray:
        """Tangential escape force for robots stuck in a local minimum (local_minima.py)."""
        cfg = self._c.escape
        if not cfg.enabled:
            return np.zeros_like(xy)
        dist = norms(xy - target)
        if self._progress is None:
            self._progress = local_minima.ProgressState.start(dist, time)
        elif np.any(retargeted):
            fresh = local_minima.ProgressState.start(dist, time)
            p = self._progress
            self._progress = local_minima.ProgressState(
                best=np.where(retargeted, fresh.best, p.best),
                since=np.where(retargeted, fresh.since, p.since),
                escape_until=np.where(retargeted, fresh.escape_until, p.escape_until),
            )
        self._progress, self.escaping = local_minima.update_progress(
            self._progress, dist, time, cfg
        )
        return local_minima.escape_force(xy, target, repulsion, self.escaping, cfg.gain)
