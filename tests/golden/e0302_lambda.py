import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0302 6:12
    dist = lambda a, b: np.linalg.norm(a - b)
    return -dist(copter_pos, target_pos)
