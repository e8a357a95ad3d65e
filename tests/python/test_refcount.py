"""No reference leaks: 10,000 calls (and 10,000 failing calls) leave every
argument's reference count, the number of live Python objects and the
process's memory where they were."""

import gc
import pathlib
import resource
import sys

import numpy as np
import pytest

import rewardc
from conftest import random_obs

CALLS = 10_000


def rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() // 1024


def live_objects():
    gc.collect()
    return len(gc.get_objects())


def assert_no_leak(fn, args):
    """Runs fn() CALLS times after a warm-up; checks refcounts, objects and memory."""
    for _ in range(100):
        fn()
    counts = [sys.getrefcount(a) for a in args]
    objects = live_objects()
    rss = rss_kib()
    for _ in range(CALLS):
        fn()
    assert [sys.getrefcount(a) for a in args] == counts
    assert live_objects() - objects < 50
    # a leak of one small object per call would be about 1 MiB by now
    assert rss_kib() - rss < 4096


@pytest.fixture
def reward(hovering):
    return rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)


def test_reward_calls(hovering, reward):
    obs = random_obs(hovering, 64, np.random.default_rng(0))
    obs["copter_pos"] = np.asfortranarray(obs["copter_pos"])
    obs["target_pos"] = obs["target_pos"].astype(np.float32)
    assert_no_leak(lambda: reward(obs), [obs, reward, *obs.values()])


def test_reward_calls_with_lists(hovering, reward):
    obs = {k: v.tolist() for k, v in random_obs(hovering, 4, np.random.default_rng(1)).items()}
    assert_no_leak(lambda: reward(obs), [obs, *obs.values()])


def test_failing_calls(hovering, reward):
    obs = random_obs(hovering, 16, np.random.default_rng(2))
    bad_dtype = dict(obs, actions=obs["actions"].astype(np.int64))
    bad_shape = dict(obs, actions=obs["actions"][:, :3])
    unknown = dict(obs, nope=obs["actions"])

    def call():
        for bad in (bad_dtype, bad_shape, unknown):
            try:
                reward(bad)
            except ValueError:
                pass

    assert_no_leak(call, [bad_dtype, bad_shape, unknown, *bad_dtype.values(), reward])


def test_params(reward):
    at = reward.params[0].at
    values = {at: 2.5}

    def call():
        reward.set_params(values)
        reward.params
        reward.source_with_params()

    assert_no_leak(call, [reward, values])


def test_check_and_compile(hovering):
    src = open(hovering.manual_reward).read()
    bad = "def reward_function(copter_pos):\n    return nope\n"

    def call():
        rewardc.check(bad, hovering)
        try:
            rewardc.compile(bad, hovering)
        except rewardc.CompileError:
            pass

    # the front end is about 100 us a call: a tenth of the calls is enough time
    global CALLS
    saved, CALLS = CALLS, CALLS // 10
    try:
        assert_no_leak(call, [src, bad, hovering])
    finally:
        CALLS = saved


def test_env_steps(hovering, reward):
    env = rewardc.VecEnv(hovering, 4, seed=0, reward=reward)
    env.reset()
    actions = np.zeros((4, 4), np.float32)
    assert_no_leak(lambda: env.step(actions), [env, actions, reward])
