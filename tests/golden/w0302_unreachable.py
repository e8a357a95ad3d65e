import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    return -d
    # expect: warning W0302 8:5
    d = d + 1.0
    return d
