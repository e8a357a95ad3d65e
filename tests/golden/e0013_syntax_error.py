import numpy as np


def reward_function(copter_pos, target_pos):
    # target_pos is read here, so no W0101 for it
    # expect: error E0013 7:35
    d = np.linalg.norm(copter_pos target_pos)
    return -d
