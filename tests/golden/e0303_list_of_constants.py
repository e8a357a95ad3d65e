import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0303 6:15
    weights = [0.5 * k for k in range(3)]
    return -np.linalg.norm(copter_pos - target_pos) * weights[1]
