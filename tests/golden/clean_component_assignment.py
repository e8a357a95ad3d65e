# One component of a local vector can be assigned (`v[k] = x`, and in torch
# code its batched form): the vector must be new (arithmetic or a call), so that
# the write changes nothing else; inside `if`, the branch taken decides.
# task: quadcopter/hovering
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels):
    to_target = target_pos - copter_pos
    to_target[2] = 0.0
    spin = np.abs(copter_angvels)
    if spin[2] > 1.0:
        spin[-1] = 1.0
    spin[0] = spin[0] * 0.5
    return -np.linalg.norm(to_target) - np.sum(spin)
