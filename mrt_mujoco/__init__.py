"""mrt_mujoco: multi-robot object transport in MuJoCo contact physics."""

import os

# Headless by default: dm_control picks its GL backend at import, and GLFW needs a display.
os.environ.setdefault("MUJOCO_GL", "egl")

from mrt_mujoco.errors import MrtError, ScenarioError
from mrt_mujoco.scenario import Scenario, load_scenario

__all__ = ["MrtError", "Scenario", "ScenarioError", "load_scenario"]
__version__ = "0.1.0"
