import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # The over-indented line is read as part of the body; no other message.
    # expect: error E0008 8:9
        penalty = 0.1 * d
    return -d - penalty
