"""How many robots it takes to cage the payload: a planar, geometric count (seed section II).

The seed report "studied the number of robots required to trap the object for various shapes".
This module computes that number for the project's formation: ``N`` robots, discs of radius
``r``, with their centres on a ring of radius ``rho`` about the payload's centre (the project's
cage radius, :func:`ring_radius`) at the angles ``phase + 2 pi k / N``. Everything here is
planar and pure numpy; nothing is simulated.

Model and assumption
--------------------
The robots are held fixed and the payload, a rigid convex body inside the ring, may translate
and rotate freely. To get out it must pass through one of the ``N`` openings between
neighbouring robots, an opening ``g = 2 rho sin(pi/N) - 2 r`` wide (the distance between the two
bodies along the line through their centres; :func:`gap_between_neighbours`). The payload is
*caged* when ``g`` is smaller than its *minimum width* ``w``, the narrowest it can present to an
opening in any orientation (:func:`min_width`): ``sqrt(3) R`` for a regular hexagon of
circumradius ``R`` (twice its apothem), the shorter side of a box, ``2 R`` for a disc.

* Necessary: every point of the opening between the two bodies lies on the segment of length
  ``g`` joining them, and a convex body that crosses a segment's line through that segment
  alone (a door of width ``g``) must have width at most ``g`` in some direction.
* Sufficient for escaping (``g > w``): the ring's inner disc has radius ``rho - r``, which holds
  the payload in any orientation (``rho >= R + r``), so the payload can turn in place until its
  narrowest direction lies along the chord between two neighbours, then slide out along the
  chord's perpendicular bisector. Its shadow on the chord stays inside the opening; the other
  robots on the near half of the ring lie even farther from the bisector than the two
  neighbours, and those on the far half only recede from the payload's circumscribed disc.

So ``g < w`` is a necessary-and-sufficient planar test for escaping *through a gap with the
robots fixed*. It ignores everything else physics does: the payload pushing robots apart (in
the simulation they are controlled, not fixed, and yield to contact forces), robots that are
off their slots, and the third dimension (a payload cannot pass over a robot here). ``g`` does
not depend on the phase, nor on the payload's pose: the count is the same for any pose.

The ring must also hold ``N`` bodies: neighbouring centres ``2 rho sin(pi/N)`` apart must be at
least ``2 r`` plus a clearance (:func:`max_robots_on_ring`).

At the scenario files' sizes the minimum is 4 robots for the hexagon (3 leave openings of
0.349 m for its 0.346 m width) and 5 for the box (4 leave 0.288 m for its 0.24 m), 3 for a disc
of either circumradius. The missions in physics agree (tests/test_caging.py): delivered, caged
throughout, at the minimum; with one robot fewer the payload leaves the ring through an opening
(the hexagon is pushed out through the one ahead, the robots drive past the box on both sides).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mrt_mujoco.scenario import ROBOT_RADIUS, FormationConfig, PayloadConfig, Scenario

FloatArray = NDArray[np.float64]

# The payload sizes of scenarios/hexagon.yaml and scenarios/box.yaml (tests check they agree),
# used for the shape a scenario does not configure, and for both without a scenario.
DEFAULT_SIZES: dict[str, float | tuple[float, float]] = {"hexagon": 0.2, "box": (0.18, 0.12)}

# The Robotarium's "too close" distance between robot centres (report.TOO_CLOSE_DISTANCE);
# what it leaves between two GRITSbot bodies is the clearance the analysis asks of a ring.
ROBOTARIUM_TOO_CLOSE = 0.135
RING_CLEARANCE = round(ROBOTARIUM_TOO_CLOSE - 2 * ROBOT_RADIUS, 12)

# Relative slack for comparisons that are exact in real numbers (a ring of six touching discs).
_EPS = 1e-12


def convex_hull(points: ArrayLike) -> FloatArray:
    """Vertices of the convex hull of planar points, counter-clockwise (Andrew's monotone chain).

    Args:
        points: (M, 2) points, in any order; repeated and collinear points are allowed.

    Returns:
        (K, 2) hull vertices, counter-clockwise, without collinear vertices. Fewer than three
        rows when the points are all on one line (K = 2) or all the same (K = 1).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        raise ValueError("no points")
    p = np.unique(p, axis=0)  # sorted by x, then y
    if len(p) < 3:
        return p

    def cross(o: FloatArray, a: FloatArray, b: FloatArray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    def chain(ordered: FloatArray) -> list[FloatArray]:
        out: list[FloatArray] = []
        for q in ordered:
            while len(out) >= 2 and cross(out[-2], out[-1], q) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = chain(p), chain(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def width(points: ArrayLike, direction: ArrayLike) -> float:
    """Width of a planar set along ``direction``: the length of its shadow on that line.

    Args:
        points: (M, 2) points (a polygon's vertices: the width of a convex polygon is that of its
            vertices).
        direction: (2,) any non-zero vector.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if norm == 0:
        raise ValueError("the direction is the zero vector")
    proj = p @ (d / norm)
    return float(proj.max() - proj.min())


def min_width(polygon_vertices: ArrayLike) -> float:
    """Minimum width of a polygon over all directions: the narrowest slot it can pass through.

    The minimum width of a convex polygon is attained with one of the two parallel supporting
    lines ("calipers") flush with an edge, so it is the smallest, over the edges of the convex
    hull, of the polygon's extent along the edge's normal (rotating calipers, here evaluated
    for all edges at once). A non-convex polygon has the width of its convex hull.

    Args:
        polygon_vertices: (M, 2) vertices, in any order.

    Returns:
        The minimum width (m); 0 for points on one line.
    """
    hull = convex_hull(polygon_vertices)
    if len(hull) < 3:
        return 0.0
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    proj = hull @ normals.T  # (vertices, edges)
    return float(np.min(proj.max(axis=0) - proj.min(axis=0)))


def disc_min_width(radius: float) -> float:
    """Minimum width of a disc (the polygon's limit of infinitely many sides): its diameter."""
    return 2.0 * radius


def regular_polygon(n: int, circumradius: float, yaw: float = 0.0) -> FloatArray:
    """Vertices (n, 2) of a regular n-gon centred on the origin, the first at angle ``yaw``."""
    if n < 3:
        raise ValueError(f"a polygon needs at least 3 vertices (got {n})")
    angles = yaw + 2.0 * np.pi * np.arange(n) / n
    return circumradius * np.column_stack([np.cos(angles), np.sin(angles)])


def box_polygon(half_x: float, half_y: float, yaw: float = 0.0) -> FloatArray:
    """Corners (4, 2) of a ``2 half_x`` by ``2 half_y`` rectangle centred on the origin."""
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * [half_x, half_y]
    c, s = math.cos(yaw), math.sin(yaw)
    return corners @ np.array([[c, s], [-s, c]])


def payload_polygon(payload: PayloadConfig) -> FloatArray:
    """The payload's footprint in its own frame (centre at the origin, yaw 0), counter-clockwise.

    A hexagon has a vertex on its x axis (as the mesh of models/payload_hexagon.xml); a box
    has its sides along the axes.
    """
    if payload.shape == "hexagon":
        return regular_polygon(6, payload.circumradius)
    half_x, half_y = payload.size  # type: ignore[misc]
    return box_polygon(half_x, half_y)


def ring_radius(
    circumradius: float, robot_radius: float = ROBOT_RADIUS, cage_gap: float = 0.0
) -> float:
    """The cage ring's radius (policy.cage_radius): the payload's circumradius, plus a robot
    radius, plus the formation's ``cage_gap``."""
    return circumradius + robot_radius + cage_gap


def ring_positions(
    n: int, rho: float, phase: float = 0.0, centre: ArrayLike = (0.0, 0.0)
) -> FloatArray:
    """Robot centres (n, 2) on a ring of radius ``rho`` at angles ``phase + 2 pi k / n``.

    The project's slots are this ring with ``phase = yaw + pi / n``
    (potential_fields.slot_positions).
    """
    angles = phase + 2.0 * np.pi * np.arange(n) / n
    return np.asarray(centre, dtype=float)[None, :] + rho * np.column_stack(
        [np.cos(angles), np.sin(angles)]
    )


def gap_between_neighbours(n: int, rho: float, robot_radius: float) -> float:
    """Width of the opening between two neighbouring robots' bodies: ``2 rho sin(pi/n) - 2 r``.

    Negative when neighbouring bodies would overlap. ``n`` must be at least 2 (one robot has
    no neighbour: the ring is open all round).
    """
    if n < 2:
        raise ValueError(f"a gap between neighbours needs at least 2 robots (got {n})")
    return 2.0 * rho * math.sin(math.pi / n) - 2.0 * robot_radius


def cages(n: int, rho: float, robot_radius: float, min_width: float) -> bool:
    """Whether ``n`` fixed robots on the ring cage a convex payload of minimum width ``min_width``.

    True when every opening between neighbours is narrower than the payload
    (``gap_between_neighbours(n, rho, r) < min_width``); never for fewer than 2 robots. The
    payload is assumed to lie inside the ring (circumradius at most ``rho - r``); whether ``n``
    bodies fit on the ring is :func:`max_robots_on_ring`'s question.
    """
    if n < 2:
        return False
    # Strictly narrower, by more than rounding: a gap equal to the width lets the payload pass.
    return gap_between_neighbours(n, rho, robot_radius) < min_width - _EPS * (rho + min_width)


def min_caging_robots(rho: float, robot_radius: float, min_width: float) -> int:
    """The smallest number of robots on the ring that cages the payload (:func:`cages`).

    Closed form: ``g < w`` if and only if ``sin(pi/N) < x = (w/2 + r) / rho``; as ``sin(pi/N)``
    decreases for ``N >= 2``, that is ``N > pi / asin(x)`` (any ``N >= 2`` if ``x > 1``). The
    closed form is checked against :func:`cages` and corrected for rounding.

    Args:
        rho: ring radius (m).
        robot_radius: robot body radius (m).
        min_width: the payload's minimum width (m), > 0.

    Returns:
        The smallest ``N >= 2`` that cages. It may not fit on the ring: compare with
        :func:`max_robots_on_ring`.
    """
    if not min_width > 0:
        raise ValueError(f"min_width must be > 0 (got {min_width})")
    if not rho > 0 or robot_radius < 0:
        raise ValueError(f"need rho > 0 and robot_radius >= 0 (got {rho}, {robot_radius})")
    x = (min_width / 2.0 + robot_radius) / rho
    n = 2 if x > 1 else max(2, math.floor(math.pi / math.asin(x)) + 1)
    while not cages(n, rho, robot_radius, min_width):
        n += 1
    while n > 2 and cages(n - 1, rho, robot_radius, min_width):
        n -= 1
    return n


def max_robots_on_ring(rho: float, robot_radius: float, clearance: float = 0.0) -> int:
    """The largest number of robots whose bodies fit on the ring with ``clearance`` between them.

    ``N`` fit when neighbouring centres, ``2 rho sin(pi/N)`` apart, are at least
    ``2 r + clearance`` apart: ``N <= pi / asin((2 r + clearance) / (2 rho))`` (at least one
    robot always fits). Touching discs (clearance 0) on a ring of radius ``2 r`` give 6.
    """
    need = 2.0 * robot_radius + clearance
    if not need > 0 or not rho > 0:
        raise ValueError(f"need rho > 0 and 2 r + clearance > 0 (got {rho}, {need})")

    def fits(n: int) -> bool:
        return n == 1 or 2.0 * rho * math.sin(math.pi / n) >= need * (1 - _EPS)

    y = need / (2.0 * rho)
    n = 1 if y > 1 else max(1, math.floor(math.pi / math.asin(y)))
    while fits(n + 1):
        n += 1
    while not fits(n):
        n -= 1
    return n


def caging_entry(
    min_width_m: float, circumradius: float, robot_radius: float, cage_gap: float, clearance: float
) -> dict[str, Any]:
    """The caging figures of one payload: the ring, the minimum count and the gaps around it."""
    rho = ring_radius(circumradius, robot_radius, cage_gap)
    n = min_caging_robots(rho, robot_radius, min_width_m)
    most = max_robots_on_ring(rho, robot_radius, clearance)
    return {
        "min_width_m": min_width_m,
        "circumradius_m": circumradius,
        "ring_radius_m": rho,
        "min_robots": n,
        "gap_m": gap_between_neighbours(n, rho, robot_radius),
        "robots_below": n - 1,
        "gap_below_m": gap_between_neighbours(n - 1, rho, robot_radius),
        "max_robots_on_ring": most,
        "fits_on_ring": n <= most,
    }


def _payload(shape: str, size: float | Sequence[float]) -> PayloadConfig:
    return PayloadConfig(shape=shape, size=size if isinstance(size, float) else tuple(size))


def caging_section(scenario: Scenario | None) -> dict[str, Any]:
    """Minimum caging counts for a hexagon and a box payload (analysis section "caging").

    The configured payload's shape takes the scenario's size, the other shape the size of its
    scenario file (:data:`DEFAULT_SIZES`); each has a reference entry ``disc`` for a disc of the
    same circumradius on the same ring. ``gap_m`` is the opening at ``min_robots`` (below the
    minimum width), ``gap_below_m`` at one robot fewer (not below it). ``max_robots_on_ring``
    keeps the Robotarium's "too close" distance between centres (``clearance_m`` between bodies).
    """
    formation = scenario.controller.formation if scenario else FormationConfig()
    configured = scenario.payload if scenario else None
    out: dict[str, Any] = {
        "robot_radius_m": ROBOT_RADIUS,
        "cage_gap_m": formation.cage_gap,
        "clearance_m": RING_CLEARANCE,
        "configured_payload": configured.shape if configured else None,
        "configured_robots": scenario.robots.count if scenario else None,
    }
    for shape, size in DEFAULT_SIZES.items():
        payload = configured if configured and configured.shape == shape else _payload(shape, size)
        R = payload.circumradius
        args = (R, ROBOT_RADIUS, formation.cage_gap, RING_CLEARANCE)
        entry = {
            "size": payload.size,
            **caging_entry(min_width(payload_polygon(payload)), *args),
            "disc": caging_entry(disc_min_width(R), *args),
        }
        if configured is payload and scenario is not None:
            entry["configured_robots_cage"] = cages(
                scenario.robots.count, entry["ring_radius_m"], ROBOT_RADIUS, entry["min_width_m"]
            )
        out[shape] = entry
    return out
