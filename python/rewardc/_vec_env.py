"""rewardc.VecEnv: rewardc's batched simulators with gymnasium's (1.x)
vector-env conventions (a gymnasium.vector.VectorEnv when gymnasium imports)."""

import numpy as np

from . import _rewardc
from ._spaces import Box, gymnasium

GYMNASIUM = gymnasium is not None
"""Whether gymnasium was found: VecEnv is then a gymnasium.vector.VectorEnv."""

if GYMNASIUM:
    from gymnasium.utils import seeding

    _Base = gymnasium.vector.VectorEnv
    _mode = getattr(gymnasium.vector, "AutoresetMode", None)
    _SAME_STEP = _mode.SAME_STEP if _mode is not None else "SameStep"
else:
    _Base = object
    _SAME_STEP = "SameStep"


class VecEnv(_Base):
    """num_envs copies of a task's simulated robot, stepped together in C++.

    VecEnv(task, num_envs, seed=0, reward=None, *, threads=1)

    task: a rewardc.Task, an id or a task file. reward: a rewardc.Reward
    compiled for the task, "manual" for the task's manual reward, or None
    (rewards are then 0: compute your own from info["observables"]).
    threads: threads stepping the batch; results do not depend on it.

    reset(seed=None, options=None) -> (obs, info)
    step(actions) -> (obs, rewards, terminated, truncated, info)

    obs: (num_envs, obs_dim) float32, the policy observation; actions:
    (num_envs, act_dim) in [-1, 1] (values outside are clamped), float32 or
    float64. Envs whose episode ended are reset within the same step
    (gymnasium's AutoresetMode.SAME_STEP, metadata["autoreset_mode"]): obs
    then holds the new episode's first observation and info["final_obs"]
    (with the mask info["_final_obs"]) the one the episode ended with.
    info["observables"]: {name: (num_envs,) or (num_envs, dim) float64}, the
    task's named observables of the state each env reached in this step,
    before any reset: what `rewards` was computed from. info["components"]:
    the reward's components, {name: (num_envs,)}. A NaN or infinite reward
    counts in non_finite_rewards and is 0, as in rewardc's trainer.

    Env i draws its randomness from (seed, i): the same seed gives the same
    rollout for any thread count. reset() without a seed uses the
    constructor's seed the first time and the previous seed + 1 after.
    The GIL is released while stepping.
    """

    metadata = {"autoreset_mode": _SAME_STEP, "render_modes": []}
    render_mode = None
    spec = None

    def __init__(self, task, num_envs, seed=0, reward=None, *, threads=1):
        self._sim = _rewardc.SimEnv(task, int(num_envs), int(threads))
        self.task = self._sim.task
        if isinstance(reward, str):
            if reward != "manual":
                raise ValueError(
                    f"reward must be a rewardc.Reward, 'manual' or None, not the string {reward!r} "
                    "(compile a reward's text with rewardc.compile)"
                )
            if self.task.manual_reward is None:
                raise ValueError(f"task {self.task.id} has no manual reward")
            with open(self.task.manual_reward, "rb") as f:
                reward = _rewardc.compile(f.read(), self.task, filename=self.task.manual_reward)
        if reward is not None:
            if not isinstance(reward, _rewardc.Reward):
                raise TypeError(
                    f"reward must be a rewardc.Reward, 'manual' or None, not {type(reward).__name__}"
                )
            self._sim.check_reward(reward)
        self.reward = reward
        self.num_envs = self._sim.num_envs
        self.obs_dim = self._sim.obs_dim
        self.act_dim = self._sim.act_dim
        self.control_dt = self._sim.control_dt
        self.max_episode_steps = self._sim.max_episode_steps
        self.single_observation_space = Box(-np.inf, np.inf, (self.obs_dim,), np.float32)
        self.single_action_space = Box(-1.0, 1.0, (self.act_dim,), np.float32)
        self.observation_space = Box(-np.inf, np.inf, (self.num_envs, self.obs_dim), np.float32)
        self.action_space = Box(-1.0, 1.0, (self.num_envs, self.act_dim), np.float32)
        self.non_finite_rewards = 0
        self.closed = False
        self._seed = int(seed)
        self._next_seed = None
        self._started = False

    @property
    def observables(self):
        """{name: shape of one env's value}, in the task's order."""
        return {name: (() if dim == 1 else (dim,)) for name, dim in self._sim.observables}

    @property
    def scripted_policies(self):
        """Names of the robot's scripted controllers ('scripted:hover', ...)."""
        return list(self._sim.scripted_policies)

    def scripted_actions(self, name):
        """The named controller's actions for the current state: (num_envs, act_dim)."""
        self._check_open()
        return self._sim.scripted_actions(name)

    @property
    def episode_step(self):
        """(num_envs,) int: control steps taken in each env's current episode."""
        return self._sim.episode_step()

    def reset(self, *, seed=None, options=None):
        self._check_open()
        if options:
            raise ValueError(f"VecEnv.reset takes no options, got {sorted(options)}")
        if seed is None:
            seed = self._seed if self._next_seed is None else self._next_seed
        elif isinstance(seed, (list, tuple, np.ndarray)):
            raise TypeError(
                "VecEnv.reset takes one seed for the batch (env i derives its own from (seed, i))"
            )
        seed = int(seed)
        if seed < 0 or seed >= 2**64:
            raise ValueError(f"seed must be in [0, 2**64), got {seed}")
        self._next_seed = (seed + 1) % 2**64
        if GYMNASIUM:
            # what gymnasium's own reset(seed=...) does: np_random follows the seed
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        obs, observables = self._sim.reset(seed)
        self._started = True
        return obs, {"observables": observables, "_observables": self._all()}

    def step(self, actions):
        self._check_open()
        if not self._started:
            raise RuntimeError("VecEnv.step before reset(): call reset() first")
        obs, rewards, terminated, truncated, final_obs, done, observables, components, bad = (
            self._sim.step(actions, self.reward)
        )
        self.non_finite_rewards += bad
        info = {
            "observables": observables,
            "_observables": self._all(),
            "components": components,
            "_components": self._all(),
            "final_obs": final_obs,
            "_final_obs": done,
        }
        return obs, rewards, terminated, truncated, info

    def close(self, **kwargs):
        self.closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def render(self):
        raise NotImplementedError("rewardc.VecEnv does not render")

    def _all(self):
        return np.ones(self.num_envs, dtype=bool)

    def _check_open(self):
        if self.closed:
            raise RuntimeError("the VecEnv is closed")

    def __repr__(self):
        return f"VecEnv({self.task.id}, num_envs={self.num_envs})"
