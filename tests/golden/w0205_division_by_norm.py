import numpy as np


def reward_function(copter_pos, target_pos, copter_linvels):
    offset = target_pos - copter_pos
    # expect: warning W0205 7:48
    heading = np.dot(copter_linvels, offset) / np.linalg.norm(offset)
    # with an epsilon it is fine
    closeness = 1.0 / (np.linalg.norm(offset) + 1e-6)
    return heading + closeness
