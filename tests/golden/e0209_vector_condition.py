import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0209 6:8
    if copter_pos > 0.5:
        return 1.0
    return -np.linalg.norm(copter_pos - target_pos)
