import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    # The string swallows the closing brace: one mistake, one message (no E0005).
    # expect: error E0004 8:17
    return -d, {"distance: -d}
