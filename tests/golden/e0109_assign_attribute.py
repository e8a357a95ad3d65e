import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: error E0109 7:5
    copter_pos.z = 0.0
    # expect: error E0109 9:5
    target_pos[2] = 2.0
    # a name for the observable's array: writing it would write the observable
    alias = copter_pos
    # expect: error E0109 13:5
    alias[0] = 1.0
    fresh = copter_pos * 2.0
    # expect: error E0109 16:5
    fresh[0:2] = 1.0
    return -d + alias[1] + fresh[0]
