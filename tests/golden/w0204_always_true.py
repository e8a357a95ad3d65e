import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # a norm is never negative
    # expect: warning W0204 8:8
    if np.linalg.norm(copter_pos) >= 0:
        d = d + 1.0
    # both sides are constants
    # expect: warning W0204 12:20
    bonus = 1.0 if 2 > 3 else 0.0
    return bonus - d
