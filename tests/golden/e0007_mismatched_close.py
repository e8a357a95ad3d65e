import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0007 6:47
    d = np.linalg.norm(copter_pos - target_pos]
    return -d
