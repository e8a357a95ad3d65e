import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0106 6:13
    total = d + 1.0
    d = np.linalg.norm(copter_pos - target_pos)
    return total - d
