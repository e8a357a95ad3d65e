import numpy as np


def reward_function(copter_pos, target_pos):
    # the header pasted twice; the call below names the inner function, so it
    # is not a recursive call
    # expect: error E0304 8:5
    def reward_function(copter_pos, target_pos):
        return -np.linalg.norm(copter_pos - target_pos)
    return reward_function(copter_pos, target_pos)
