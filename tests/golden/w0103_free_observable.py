import numpy as np


def reward_function(copter_pos):
    # expect: warning W0103 6:37
    d = np.linalg.norm(copter_pos - target_pos)
    return -d
