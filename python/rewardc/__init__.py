"""rewardc from Python: check, compile and evaluate reward functions on numpy
arrays, and run rewardc's batched robot simulators from your own RL code.

    import rewardc
    task = rewardc.Task("quadcopter/hovering")
    for d in rewardc.check(source, task):          # what `rewardc check` says
        print(d)
    reward = rewardc.compile(source, task)         # rewardc.CompileError on errors
    rewards, components = reward({"copter_pos": pos, ...})   # (N,) and {name: (N,)}
    env = rewardc.VecEnv(task, num_envs=4096, seed=0, reward=reward)
    obs, info = env.reset()
    obs, rewards, terminated, truncated, info = env.step(actions)

docs/python.md describes every function; help(rewardc.compile) and the
others say the same.
"""

from ._rewardc import (
    CompileError,
    Diagnostic,
    Label,
    Metric,
    Observable,
    Param,
    Reward,
    SuccessGoal,
    Task,
    TaskError,
    __version__,
    check,
    compile,
    explain,
    tasks,
)
from ._spaces import Box
from ._vec_env import GYMNASIUM, VecEnv

__all__ = [
    "Box",
    "CompileError",
    "Diagnostic",
    "GYMNASIUM",
    "Label",
    "Metric",
    "Observable",
    "Param",
    "Reward",
    "SuccessGoal",
    "Task",
    "TaskError",
    "VecEnv",
    "__version__",
    "check",
    "compile",
    "explain",
    "tasks",
]
