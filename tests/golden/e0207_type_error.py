import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # indexing a scalar
    # expect: error E0207 8:9
    x = d[0]
    # calling a number
    # expect: error E0207 11:9
    y = 2.0(d)
    # a string in arithmetic
    # expect: error E0207 14:12
    return "reward" + d
    # x and y are never read
    # expect: warning W0102 8:5
    # expect: warning W0102 11:5
