"""The GIL is released while compiling, evaluating and stepping: another
Python thread keeps running during those calls; calls from several threads
on one reward or env give the results of the same calls made in turn."""

import pathlib
import threading
import time

import numpy as np
import pytest

import rewardc
from conftest import random_obs, same_values


def longest_pause_during(call):
    """Runs call() in a thread; returns (its duration, the longest gap in the
    main thread's Python loop while it ran). Holding the GIL makes the gap
    the whole call."""
    done = threading.Event()
    span = {}

    def worker():
        span["start"] = time.perf_counter()
        call()
        span["end"] = time.perf_counter()
        done.set()

    ticks = []
    t = threading.Thread(target=worker)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    t.join()
    inside = [x for x in ticks if span["start"] <= x <= span["end"]]
    edges = [span["start"]] + inside + [span["end"]]
    return span["end"] - span["start"], max(b - a for a, b in zip(edges, edges[1:]))


def assert_released(call):
    duration, gap = longest_pause_during(call)
    assert duration > 0.02, f"the call took {duration:.3f} s: too short to tell"
    assert gap < duration / 2, f"the main thread stopped for {gap:.3f} s of a {duration:.3f} s call"


# about 400 ops per env: one call on 100,000 envs takes a tenth of a second
HEAVY = """def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    total = 0.0
    for i in range(64):
        total = total + np.exp(-d * (1.0 + 0.01 * i)) * np.sin(total + i)
    return total
"""


def test_evaluation_releases_the_gil(hovering):
    reward = rewardc.compile(HEAVY, hovering)
    obs = random_obs(hovering, 100_000, np.random.default_rng(0))
    assert_released(lambda: reward(obs))


def test_compile_releases_the_gil(hovering):
    lines = [f"    x{i} = np.linalg.norm(copter_pos - target_pos) * {1 + i / 1e4}" for i in range(3000)]
    src = "def reward_function(copter_pos, target_pos):\n" + "\n".join(lines) + "\n    return -x2999\n"
    assert_released(lambda: rewardc.compile(src, hovering))


def test_step_releases_the_gil(hovering):
    env = rewardc.VecEnv(hovering, 20_000, seed=0, reward="manual")
    env.reset()
    actions = np.zeros((20_000, 4), np.float32)
    assert_released(lambda: env.step(actions))


def test_threads_share_a_reward_safely(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    batches = [random_obs(hovering, n, np.random.default_rng(n)) for n in (100, 257, 1000, 3)]
    want = [reward(b)[0] for b in batches]
    errors = []

    def worker(k):
        try:
            for i in range(200):
                j = (i + k) % len(batches)
                assert same_values(reward(batches[j])[0], want[j])
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[0]
