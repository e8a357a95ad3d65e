import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0004 7:12
    # expect: warning W0102 7:5
    name = "distance
    return -np.linalg.norm(copter_pos - target_pos)
