import numpy as np


def distance(a, b, depth=3):
    # expect: error E0108 6:12
    return distance(a, b, depth - 1) + np.linalg.norm(a - b)


def reward_function(copter_pos, target_pos):
    return -distance(copter_pos, target_pos)
