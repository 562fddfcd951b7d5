"""One mission: environment + policy + monitor (+ recorder), from reset to a final mode.

Failures of the mission (a mode's budget or the time limit exceeded, an unhealthy simulation)
are reported, never raised; Ctrl-C stops the run cleanly with the recording so far.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from dm_control.rl.control import PhysicsError
from tqdm import tqdm

from mrt_mujoco import supervisor
from mrt_mujoco.environment import make_environment
from mrt_mujoco.policy import SeedPolicy, Step
from mrt_mujoco.recorder import Recorder
from mrt_mujoco.report import Monitor
from mrt_mujoco.scenario import Scenario
from mrt_mujoco.supervisor import Mode

# The payload is a prism resting on a face: tipping it or lifting it means the physics went
# wrong (or the robots climbed it), and the mission cannot be trusted.
MAX_PAYLOAD_TILT = 0.35  # rad
MAX_PAYLOAD_LIFT = 0.02  # m above its resting height


@dataclass(frozen=True)
class MissionResult:
    report: dict
    out_dir: Path | None

    @property
    def success(self) -> bool:
        return bool(self.report["success"])


def health_problem(obs: dict, rest_height: float) -> str | None:
    """A reason the simulation cannot be trusted, or None."""
    # A NaN or an infinity anywhere makes the sum non-finite: one reduction, not two scans.
    if not math.isfinite(float(obs["robot_poses"].sum()) + float(obs["payload_pose"].sum())):
        return "the simulation state is not finite"
    if float(obs["payload_tilt"]) > MAX_PAYLOAD_TILT:
        return f"the payload tipped over ({np.degrees(float(obs['payload_tilt'])):.0f} deg)"
    if float(obs["payload_height"]) > rest_height + MAX_PAYLOAD_LIFT:
        return "the payload left the floor"
    return None


def run_mission(
    scenario: Scenario,
    out_dir: Path | None = None,
    record: bool = True,
    progress: bool = False,
    on_step: Callable[[object, Step], None] | None = None,
) -> MissionResult:
    """Run the scenario to delivery or failure; write ``report.json`` (and the recording).

    Args:
        scenario: the validated scenario.
        out_dir: where ``report.json`` and ``recording.rrd`` go; None writes nothing.
        record: write the rerun recording (needs ``out_dir``).
        progress: show a progress bar of simulated time and mode on stderr.
        on_step: called with the physics and the policy's :class:`Step` after every control
            step (a viewer's sync, a figure's data collection).
    """
    wall0 = time.perf_counter()
    tenv = make_environment(scenario)
    env, physics, task = tenv.env, tenv.physics, tenv.task
    policy = SeedPolicy(scenario)
    monitor = Monitor(scenario)
    recorder = None
    if record and out_dir is not None:
        recorder = Recorder(
            Path(out_dir) / "recording.rrd", tenv.scene.model, tenv.scene.index, scenario
        )
    dt = scenario.sim.substeps * scenario.sim.timestep
    rest_height = scenario.payload.height / 2
    interrupted = False
    bar = tqdm(
        total=round(scenario.sim.time_limit, 1),
        unit="sim s",
        disable=not progress,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}, {rate_fmt}{postfix}]",
    )
    shown_mode = None
    last_state = None
    events: list[tuple[float, str, str]] = []
    ts = None
    try:
        ts = env.reset()
        if recorder is not None:
            recorder.log_static(physics.data)
        while True:
            obs = ts.observation
            action = policy(obs)
            step = policy.last
            if policy.state != last_state:
                last_state = policy.state
                events.append((float(obs["time"]), last_state.mode.label, last_state.reason))
            if step.mode is not shown_mode:
                shown_mode = step.mode
                bar.set_postfix_str(f"mode: {shown_mode.label}")
            if step.mode.final:
                break
            try:
                ts = env.step(action)
            except PhysicsError as error:
                policy.state = supervisor.fail(
                    policy.state, float(physics.data.time), f"unstable simulation: {error}"
                )
                break
            obs = ts.observation
            # The report judges the true poses, not the (possibly noisy) measured ones.
            truth = task.true_robot_poses
            monitor.update(
                truth,
                obs["payload_pose"][:2],
                step.mode,
                step.measures.formation_error,
                action,
                step.saturated,
                task.contacts,
            )
            if recorder is not None:
                recorder.append(
                    physics.data,
                    truth[:, 2],
                    step.heading_desired,
                    step.measures.formation_error,
                    obs["payload_pose"][:2],
                    action,
                    step.mode.label,
                )
            if on_step is not None:
                on_step(physics, step)
            bar.update(dt)
            problem = health_problem(obs, rest_height)
            if problem is not None:
                policy.state = supervisor.fail(policy.state, float(obs["time"]), problem)
                break
            if ts.last():
                policy.state = supervisor.fail(
                    policy.state,
                    float(obs["time"]),
                    f"time limit of {scenario.sim.time_limit:g} s reached in {step.mode.label}",
                )
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if recorder is not None:
            recorder.close()
    if policy.state != last_state:
        events.append((policy.state.entered, policy.state.mode.label, policy.state.reason))
    wall = time.perf_counter() - wall0
    sim_time = float(physics.data.time)
    final = ts.observation if ts is not None else task.get_observation(physics)
    report = {
        "success": policy.state.mode is Mode.DELIVERED and not interrupted,
        "scenario": scenario.name,
        "seed": scenario.seed,
        "result": "interrupted" if interrupted else policy.state.mode.label,
        "reason": "interrupted by the user" if interrupted else policy.state.reason,
        "interrupted": interrupted,
        "payload_final_error_m": round(
            float(np.linalg.norm(final["payload_pose"][:2] - np.asarray(scenario.goal.position))),
            4,
        ),
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(wall, 3),
        "realtime_factor": round(sim_time / wall, 2) if wall > 0 else None,
        **monitor.summary(dt),
        "failed_robots": policy.failed,
        "events": [{"time_s": round(t, 3), "mode": m, "reason": r} for t, m, r in events],
        "control_steps": monitor.steps,
    }
    if recorder is not None:
        report["recording"] = str(recorder.path)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return MissionResult(report=report, out_dir=Path(out_dir) if out_dir is not None else None)
