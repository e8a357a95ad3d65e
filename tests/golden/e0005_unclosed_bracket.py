import numpy as np


def reward_function(copter_pos, target_pos):
    # the error points at the bracket left open, not at the end of the file
    # expect: error E0005 7:23
    d = np.linalg.norm((copter_pos - target_pos)
    return -d
