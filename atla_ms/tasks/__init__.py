"""The four tool tasks as ManiSkill environments; importing this package registers them.

import gymnasium as gym
env = gym.make("atla_ms.tasks:ToolPush-v1", obs_mode="state", tools=["hammer", "axe"])
obs, info = env.reset(seed=0, options={"tool": "hammer"})
"""

from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.hammer import HAMMER, ToolHammerEnv
from atla_ms.tasks.lift import LIFT, ToolLiftEnv
from atla_ms.tasks.push import PUSH, ToolPushEnv
from atla_ms.tasks.spec import TaskSpec
from atla_ms.tasks.sweep import SWEEP, ToolSweepEnv

#: Short task name -> (environment id, spec).
TASKS: dict[str, tuple[str, TaskSpec]] = {
    "push": ("ToolPush-v1", PUSH),
    "lift": ("ToolLift-v1", LIFT),
    "sweep": ("ToolSweep-v1", SWEEP),
    "hammer": ("ToolHammer-v1", HAMMER),
}

__all__ = ["TASKS", "TaskSpec", "ToolTaskEnv", "ToolPushEnv", "ToolLiftEnv", "ToolSweepEnv", "ToolHammerEnv"]
