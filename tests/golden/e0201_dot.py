import numpy as np


def reward_function(copter_pos, copter_rot):
    # expect: error E0201 6:12
    return np.dot(copter_pos, copter_rot)
