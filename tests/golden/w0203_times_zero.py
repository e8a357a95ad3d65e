import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: warning W0203 7:12
    spin = 0.0 * np.sum(np.abs(copter_angvels))
    return -d - spin
