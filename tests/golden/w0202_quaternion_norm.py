import numpy as np


def reward_function(copter_pos, target_pos, copter_rot):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: warning W0202 7:20
    orientation = -np.linalg.norm(copter_rot)
    return -d + orientation
