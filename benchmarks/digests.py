"""Digests of whole trajectories: does a change leave the simulation bit for bit as it was?

For each mission, one line: its name, the SHA-256 (first 16 hex digits) of ``qpos`` and
``ctrl`` after every control step, and its outcome (result, simulated time, counts). Run it
in two checkouts and compare:

    python benchmarks/digests.py --out before.txt      # in the checkout before the change
    python benchmarks/digests.py --out after.txt       # and after it
    diff before.txt after.txt

The default missions: the four public scenarios (hexagon with two seeds), the cage-loss
regression scenario of the tests, one and two robot failures, pose noise with a period of
latency, a wheel bias on the box, and the 12-, 24- and 48-robot missions of the scaling
benchmark (``bench.py``); scenario files given on the command line are added. A speed-up that
keeps every digest computes exactly what the code before it computed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
for folder in (REPO, REPO / "benchmarks"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

# (label, scenario file or robot count of a scaled mission, overrides)
Case = tuple[str, str | int, dict[str, Any]]

CASES: list[Case] = [
    ("hexagon", "scenarios/hexagon.yaml", {}),
    ("hexagon seed 7", "scenarios/hexagon.yaml", {"seed": 7}),
    ("box", "scenarios/box.yaml", {}),
    ("detour", "scenarios/detour.yaml", {}),
    ("clutter", "scenarios/clutter.yaml", {}),
    ("payload leaves cage", "tests/scenarios/payload_leaves_cage.yaml", {}),
    (
        "hexagon, robot 2 fails at 12 s",
        "scenarios/hexagon.yaml",
        {"disturbances.robot_failures": [{"robot": 2, "time": 12.0}]},
    ),
    (
        "hexagon, robots 0 and 3 fail at 3 and 18 s",
        "scenarios/hexagon.yaml",
        {
            "disturbances.robot_failures": [
                {"robot": 0, "time": 3.0},
                {"robot": 3, "time": 18.0},
            ]
        },
    ),
    (
        "hexagon, noise 1 cm / 0.05 rad, latency 1",
        "scenarios/hexagon.yaml",
        {
            "disturbances.pose_noise.position": 0.01,
            "disturbances.pose_noise.heading": 0.05,
            "disturbances.latency_steps": 1,
        },
    ),
    ("box, wheel bias 2 rad/s", "scenarios/box.yaml", {"disturbances.wheel_bias": [-2.0, 2.0]}),
    ("12 robots (bench.py)", 12, {}),
    ("24 robots (bench.py)", 24, {}),
    ("48 robots (bench.py)", 48, {}),
]


def digest(case: Case) -> str:
    """The line of one mission: label, digest, outcome."""
    import numpy as np

    from mrt_mujoco.scenario import load_scenario
    from mrt_mujoco.sim.mission import Mission

    label, source, overrides = case
    if isinstance(source, int):
        from bench import scaled_dict, with_time_limit

        scenario = with_time_limit(scaled_dict(source), None)
    else:
        scenario = load_scenario(REPO / source, overrides)  # an absolute path stays itself
    h = hashlib.sha256()

    def on_step(physics: Any, _info: Any) -> None:
        h.update(np.ascontiguousarray(physics.data.qpos).tobytes())
        h.update(np.ascontiguousarray(physics.data.ctrl).tobytes())

    report = Mission(scenario, record=False).run(on_step=on_step).report
    outcome = {k: report[k] for k in ("result", "sim_time_s", "counts")}
    return f"{label}: {h.hexdigest()[:16]} {json.dumps(outcome, sort_keys=True)}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", help="more scenario files to digest")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="also write the lines to this file")
    args = parser.parse_args(argv)
    cases = CASES + [(str(p), str(Path(p).resolve()), {}) for p in args.scenarios]
    lines = []
    with ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn")) as pool:
        for line in pool.map(digest, cases):
            print(line, flush=True)
            lines.append(line)
    if args.out is not None:
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
