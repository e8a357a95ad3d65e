# A two-byte sequence cut short at the end of a string literal.
import numpy as np


def reward_function(copter_pos, target_pos):
    # expect: error E0001 8:16
    # expect: warning W0102 8:5
    name = "caf√"
    return -np.linalg.norm(copter_pos - target_pos)
