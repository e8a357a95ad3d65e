import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: error E0109 7:5
    copter_pos.z = 0.0
    # expect: error E0109 9:5
    target_pos[2] = 2.0
    return -d
