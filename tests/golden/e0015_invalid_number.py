import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: error E0015 7:13
    scale = 1__0
    # expect: error E0015 9:14
    weight = 1j
    # expect: error E0015 11:14
    offset = 007
    # expect: error E0015 13:12
    bias = 1_
    return scale * weight * d + offset + bias
