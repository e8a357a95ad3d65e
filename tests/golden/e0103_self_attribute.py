import numpy as np


def reward_function(copter_pos):
    # expect: error E0103 6:37
    d = np.linalg.norm(copter_pos - self.target_pos)
    return -d
