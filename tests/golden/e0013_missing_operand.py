import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: error E0013 7:20
    reward = 1.0 - * d
    return reward
