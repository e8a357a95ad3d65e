import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    if d < 0.5:
        bonus = 1.0
    else:
    # One tab-indented line: one message, not another on the line after it.
    # expect: error E0010 11:2
	bonus = 0.0
    return bonus - d
