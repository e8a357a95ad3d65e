import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0301 6:5
    try:
        d = np.linalg.norm(copter_pos - target_pos)
    except Exception:
        d = 0.0
    return -d
