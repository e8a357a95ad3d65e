import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0203 6:9
    d = np.linalg.norm(copter_pos, target_pos, 2, 0)
    # expect: error E0203 8:9
    e = np.clip(copter_pos[2], 0.0)
    return -d - e
