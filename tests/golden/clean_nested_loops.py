"""Nested loops whose bounds depend on the outer loop's variable: no diagnostics."""
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels):
    # pairwise products below the diagonal
    cross = 0.0
    for i in range(3):
        for j in range(i):
            cross = cross + copter_pos[i] * target_pos[j]
    # a bound that shrinks, and one that starts at the outer variable
    spin = 0.0
    for i in range(3):
        for k in range(i, 3):
            spin += copter_angvels[k] ** 2 / (i + 1)
        for k in range(3 - i):
            spin -= 0.1 * abs(copter_angvels[k])
    return -np.linalg.norm(copter_pos - target_pos) + 0.01 * cross - 0.05 * spin
