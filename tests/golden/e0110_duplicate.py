import numpy as np


# expect: error E0110 5:33
def reward_function(copter_pos, copter_pos):
    return -np.linalg.norm(copter_pos)


def helper(x):
    return x


# expect: error E0110 14:5
def helper(x):
    return 2.0 * x
