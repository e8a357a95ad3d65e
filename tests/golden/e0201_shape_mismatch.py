import numpy as np


def reward_function(copter_pos, actions):
    # a 3-vector minus a 4-vector
    # expect: error E0201 7:9
    e = copter_pos - actions
    return -np.sum(e)
