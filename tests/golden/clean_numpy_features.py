"""A reward exercising the numpy-style language: no diagnostics."""
import math

import numpy as np
from numpy import linalg

# module-level constants
HEIGHT_LOW = 0.8
HEIGHT_HIGH = 3.0


def height_bonus(z, low=HEIGHT_LOW, high=HEIGHT_HIGH):
    """A helper called from the reward; defaults make `low` and `high` constants."""
    return 1.0 if low <= z <= high else 0.0


def reward_function(copter_pos: np.ndarray, target_pos, copter_angvels, actions) -> float:
    """Reward closeness to the target, penalise spinning and large actions."""
    # tuple unpacking and indexing
    x, y, z = copter_pos[0], copter_pos[1], copter_pos[2]
    dx, dy, dz = target_pos - copter_pos
    distance = linalg.norm(target_pos - copter_pos)
    planar = math.sqrt(dx ** 2 + dy ** 2)

    # augmented assignment and a loop with a constant bound
    spin = 0.0
    for i in range(3):
        spin += copter_angvels[i] ** 2
    spin *= 0.5

    # numbers in several spellings
    eps = 1e-6
    half = .5
    big = 1_000
    mask = 0x10

    # np.clip / np.where / np.minimum, line continuations
    closeness = np.clip(1.0 - distance / (planar + 1.0 + eps), 0.0, 1.0)
    action_cost = np.sum(np.where(np.abs(actions) > half, np.abs(actions), 0.0)) \
        / (big + mask)
    capped = np.minimum(spin, 4.0); height = height_bonus(z)

    # a condition with `and`, `not` and a chained comparison
    if not (x > 10.0) and -5.0 < y < 5.0:
        bonus = 0.1
    elif dz > 0.0:
        bonus = 0.05
    else:
        bonus = 0.0

    total = (5.0 * closeness
             + height
             + bonus
             - 0.2 * capped
             - 0.1 * action_cost)
    return total, {
        "closeness": 5.0 * closeness,
        "height": height,
        "bonus": bonus,
        "spin": -0.2 * capped,
        "actions": -0.1 * action_cost,
    }
