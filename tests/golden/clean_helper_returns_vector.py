# Only the reward function's result must be a number: a helper may return a
# vector that its caller reduces.
import numpy as np


def offset(copter_pos, target_pos):
    return copter_pos - target_pos


def reward_function(copter_pos, target_pos):
    return -np.linalg.norm(offset(copter_pos, target_pos))
