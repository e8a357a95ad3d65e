import numpy as np


def reward_function(copter_pos, target_pos):
    # `$` and `?` start no token, nor does a non-ASCII letter outside a string
    # expect: error E0003 7:24
    d = np.linalg.norm($copter_pos - target_pos)
    # expect: error E0003 9:22
    penalty = 0.1 * d?
    # expect: error E0003 11:24
    return -d - penaltyé
