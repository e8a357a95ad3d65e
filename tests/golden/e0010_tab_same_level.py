import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    if d < 0.5:
        d = d * 0.5
    # eight columns with a tab of 8, one with a tab of 1
    # expect: error E0010 10:2
	d = d * 2.0
    return -d
