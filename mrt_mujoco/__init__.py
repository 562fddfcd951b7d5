"""mrt_mujoco: multi-robot object transport in MuJoCo contact physics."""

from mrt_mujoco.errors import MrtError, ScenarioError
from mrt_mujoco.scenario import Scenario, load_scenario

__all__ = ["MrtError", "Scenario", "ScenarioError", "load_scenario"]
__version__ = "0.1.0"
