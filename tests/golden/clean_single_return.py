import numpy as np


def reward_function(copter_pos, target_pos):
    total = -np.linalg.norm(copter_pos - target_pos)
    return total
