import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0006 6:48
    d = np.linalg.norm(copter_pos - target_pos))
    return -d
