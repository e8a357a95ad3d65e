"""rewardc.VecEnv: gymnasium's vector-env conventions over rewardc's
simulators, and the same rollout as the simulator the CLI uses
(rollout_helper drives sim::MakeTaskEnv from C++ with the same actions)."""

import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import rewardc
from conftest import same_values

SIMULATED = [t for t in rewardc.tasks() if rewardc.Task(t).simulated]


def helper_rollout(task, n, seed, actions, threads, tmp_path):
    """The C++ reference: (reset obs, [per step: before, after, rewards, terminated, truncated, observables])."""
    helper = os.environ.get("REWARDC_ROLLOUT_HELPER")
    if not helper:
        pytest.skip("REWARDC_ROLLOUT_HELPER is not set (run through ctest)")
    steps = actions.shape[0]
    actions_file = tmp_path / "actions.bin"
    out_file = tmp_path / "rollout.bin"
    actions.astype(np.float32).tofile(actions_file)
    subprocess.run([helper, task, str(n), str(seed), str(steps), str(threads), actions_file, out_file], check=True)
    env = rewardc.VecEnv(task, n)
    total_dim = sum(int(np.prod(s)) if s else 1 for s in env.observables.values())
    data = out_file.read_bytes()
    at = 0

    def take(dtype, count):
        nonlocal at
        a = np.frombuffer(data, dtype=dtype, count=count, offset=at)
        at += a.nbytes
        return a

    reset_obs = take(np.float32, n * env.obs_dim).reshape(n, env.obs_dim)
    steps_out = []
    for _ in range(steps):
        before = take(np.float32, n * env.obs_dim).reshape(n, env.obs_dim)
        after = take(np.float32, n * env.obs_dim).reshape(n, env.obs_dim)
        rewards = take(np.float64, n)
        terminated = take(np.uint8, n).astype(bool)
        truncated = take(np.uint8, n).astype(bool)
        observables = take(np.float64, total_dim * n)
        steps_out.append((before, after, rewards, terminated, truncated, observables))
    assert at == len(data)
    return reset_obs, steps_out


def component_major(env, observables):
    """info["observables"] in the batch's order: each component's N values in turn."""
    parts = []
    for name in env.observables:
        v = observables[name]
        parts.append(v.reshape(env.num_envs, -1).T.ravel())
    return np.concatenate(parts)


@pytest.mark.parametrize("task", SIMULATED)
def test_rollout_matches_the_cli_simulator(task, tmp_path):
    # random actions end most episodes early; where they cannot (a ball on a
    # table), the rollout runs past the time limit so that truncation resets too
    n, seed = 16, 11
    probe = rewardc.VecEnv(task, n)
    steps = 120 if probe.max_episode_steps > 400 else probe.max_episode_steps + 2
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(steps, n, probe.act_dim)).astype(np.float32)
    reset_obs, ref = helper_rollout(task, n, seed, actions, 1, tmp_path)
    env = rewardc.VecEnv(task, n, seed=seed, reward="manual", threads=2)
    obs, info = env.reset()
    assert np.array_equal(obs, reset_obs)
    ended = 0
    for s in range(steps):
        obs, rewards, terminated, truncated, info = env.step(actions[s])
        before, after, want_rewards, want_term, want_trunc, want_observables = ref[s]
        assert np.array_equal(obs, after), s
        assert same_values(rewards, want_rewards), s
        assert np.array_equal(terminated, want_term) and np.array_equal(truncated, want_trunc), s
        assert same_values(component_major(env, info["observables"]), want_observables), s
        done = terminated | truncated
        assert np.array_equal(info["_final_obs"], done)
        assert np.array_equal(info["final_obs"][done], before[done])
        ended += int(done.sum())
    assert ended > 0, "no episode ended: the autoreset path went untested"


def test_spaces_and_shapes(hovering):
    env = rewardc.VecEnv(hovering, 5, seed=3)
    assert env.num_envs == 5
    assert env.single_action_space.shape == (4,) and env.action_space.shape == (5, 4)
    assert env.single_observation_space.shape == (env.obs_dim,)
    assert env.observation_space.shape == (5, env.obs_dim)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert np.all(np.isinf(env.observation_space.low))
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert env.metadata["autoreset_mode"] is not None
    obs, info = env.reset()
    assert obs.shape == (5, env.obs_dim) and obs.dtype == np.float32
    assert set(info["observables"]) == set(env.observables)
    assert info["observables"]["copter_pos"].shape == (5, 3)
    sample = env.action_space.sample()
    assert sample.shape == (5, 4) and env.action_space.contains(sample)
    obs, rewards, terminated, truncated, info = env.step(sample)
    assert rewards.shape == (5,) and rewards.dtype == np.float64 and not rewards.any()  # reward=None
    assert terminated.dtype == bool and truncated.dtype == bool
    assert info["components"] == {}
    assert info["final_obs"].shape == obs.shape
    assert env.control_dt > 0 and env.max_episode_steps > 0
    assert "scripted:hover" in env.scripted_policies
    assert repr(env) == "VecEnv(quadcopter/hovering, num_envs=5)"


def test_same_seed_same_rollout_for_any_thread_count(hovering):
    def rollout(threads, seed):
        env = rewardc.VecEnv(hovering, 9, seed=seed, reward="manual", threads=threads)
        obs, _ = env.reset()
        out = [obs]
        rng = np.random.default_rng(1)
        for _ in range(30):
            obs, r, te, tr, _ = env.step(rng.uniform(-1, 1, (9, 4)))
            out += [obs, r, te, tr]
        return out

    a, b, c = rollout(1, 5), rollout(3, 5), rollout(1, 6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])


def test_reset_seeds(hovering):
    env = rewardc.VecEnv(hovering, 4, seed=21)
    first, _ = env.reset()
    second, _ = env.reset()
    assert not np.array_equal(first, second)  # seed 22
    again, _ = env.reset(seed=21)
    assert np.array_equal(first, again)
    assert np.array_equal(rewardc.VecEnv(hovering, 4, seed=22).reset()[0], second)
    with pytest.raises(TypeError, match="one seed for the batch"):
        env.reset(seed=[1, 2, 3, 4])
    with pytest.raises(ValueError, match="no options"):
        env.reset(options={"reset_mask": np.ones(4, bool)})
    with pytest.raises(ValueError, match="seed must be"):
        env.reset(seed=-1)


def test_episodes_end_and_restart(hovering):
    env = rewardc.VecEnv(hovering, 6, seed=2)
    start, _ = env.reset()
    off = np.full((6, 4), -1.0, np.float32)  # motors off: every copter falls out of the box
    for step in range(1, env.max_episode_steps + 1):
        obs, _, terminated, truncated, info = env.step(off)
        if terminated.any():
            break
    assert terminated.all() and not truncated.any()
    # reset in the same step: level and at rest again (obs[3:18]: axes, velocities)
    assert np.array_equal(obs[:, 3:18], start[:, 3:18])
    assert not np.array_equal(info["final_obs"][:, 3:18], obs[:, 3:18])
    assert np.all(env.episode_step == 0)
    # the observables are those of the state the episode ended in
    assert np.all(info["observables"]["copter_pos"][:, 2] < 1.0)


def test_scripted_hover_reaches_the_time_limit(hovering):
    env = rewardc.VecEnv(hovering, 3, seed=4)
    env.reset()
    for _ in range(env.max_episode_steps):
        obs, _, terminated, truncated, info = env.step(env.scripted_actions("scripted:hover"))
        assert not terminated.any()
    assert truncated.all()
    with pytest.raises(ValueError, match="no scripted policy `scripted:dance`"):
        env.scripted_actions("scripted:dance")


def test_reward_in_the_env_equals_the_reward_on_its_observables(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    env = rewardc.VecEnv(hovering, 8, seed=1, reward=reward)
    env.reset()
    rng = np.random.default_rng(2)
    for _ in range(20):
        _, rewards, _, _, info = env.step(rng.uniform(-1, 1, (8, 4)).astype(np.float32))
        want, parts = reward(info["observables"])
        assert same_values(rewards, want)
        assert all(same_values(info["components"][k], parts[k]) for k in parts)
    # tuning the reward's weights reaches the env too
    reward.set_params({reward.params[0].at: 0.0})
    _, rewards, _, _, info = env.step(np.zeros((8, 4), np.float32))
    assert same_values(rewards, reward(info["observables"])[0])
    assert env.non_finite_rewards == 0


def test_bad_arguments(hovering):
    env = rewardc.VecEnv(hovering, 4)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros((4, 4)))
    env.reset()
    with pytest.raises(ValueError, match=r"actions must have shape \(4, 4\) \(num_envs, act_dim\), got \(4, 3\)"):
        env.step(np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"got \(4,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="actions has dtype int64"):
        env.step(np.zeros((4, 4), dtype=np.int64))
    with pytest.raises(TypeError, match="actions cannot be read"):
        env.step([[1.0], [2.0, 3.0]])
    env.step(np.zeros((4, 4)).T.copy().T)  # any strides, float64
    env.step(np.full((4, 4), np.nan, np.float32))  # NaN is clamped like any value out of range
    with pytest.raises(ValueError, match="num_envs must be >= 1"):
        rewardc.VecEnv(hovering, 0)
    with pytest.raises(ValueError, match="threads must be >= 1"):
        rewardc.VecEnv(hovering, 2, threads=0)
    other = rewardc.compile(pathlib.Path(rewardc.Task("manipulator/ball_catching").manual_reward), "manipulator/ball_catching")
    with pytest.raises(ValueError, match="compiled for task manipulator/ball_catching"):
        rewardc.VecEnv(hovering, 2, reward=other)
    with pytest.raises(ValueError, match="'manual' or None"):
        rewardc.VecEnv(hovering, 2, reward="def reward_function(): return 1.0")
    with pytest.raises(TypeError):
        rewardc.VecEnv(hovering, 2, reward=3)
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.zeros((4, 4)))
    with rewardc.VecEnv(hovering, 2) as scoped:
        scoped.reset()
    assert scoped.closed


STAND_IN = """
    # a stand-in for gymnasium (not packaged in Debian 12): just the names rewardc uses
    import enum
    class AutoresetMode(enum.Enum):
        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"
    class VectorEnv:
        closed = False
"""


def test_gymnasium_vector_env_when_gymnasium_imports(tmp_path):
    pkg = tmp_path / "gymnasium"
    (pkg / "vector").mkdir(parents=True)
    (pkg / "spaces").mkdir()
    (pkg / "utils").mkdir()
    (pkg / "__init__.py").write_text("from . import spaces, utils, vector\n")
    (pkg / "utils" / "__init__.py").write_text("")
    (pkg / "utils" / "seeding.py").write_text(
        "import numpy as np\ndef np_random(seed=None):\n    return np.random.default_rng(seed), seed\n")
    (pkg / "vector" / "__init__.py").write_text(textwrap.dedent(STAND_IN))
    (pkg / "spaces" / "__init__.py").write_text("class Box:\n    def __init__(self, low, high, shape, dtype):\n        self.shape = shape\n")
    script = textwrap.dedent("""
        import numpy as np, gymnasium, rewardc
        env = rewardc.VecEnv("quadcopter/hovering", 3, seed=7)
        assert rewardc.GYMNASIUM and isinstance(env, gymnasium.vector.VectorEnv)
        assert isinstance(env.action_space, gymnasium.spaces.Box) and env.action_space.shape == (3, 4)
        assert env.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.SAME_STEP
        obs, info = env.reset()
        assert env._np_random_seed == 7 and obs.shape == (3, env.obs_dim)
        env.step(np.zeros((3, 4)))
        print("ok")
    """)
    run = lambda extra: subprocess.run(
        [sys.executable, "-c", script],
        env=dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}", **extra),
        capture_output=True, text=True)
    r = run({})
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
    r = run({"REWARDC_GYMNASIUM": "0"})  # as if it were absent
    assert r.returncode != 0 and "AssertionError" in r.stderr


def test_plain_class_without_gymnasium():
    if rewardc.GYMNASIUM:
        pytest.skip("gymnasium is installed")
    env = rewardc.VecEnv("quadcopter/hovering", 2)
    assert type(env).__mro__[1] is object
    assert isinstance(env.action_space, rewardc.Box)
