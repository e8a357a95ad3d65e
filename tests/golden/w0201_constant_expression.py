import numpy as np


def reward_function(copter_pos, target_pos):
    # the paper's manual reward measured target_pos - target_pos
    # expect: warning W0201 7:24
    d = np.linalg.norm(target_pos - target_pos)
    return -d - 0.1 * copter_pos[2]
