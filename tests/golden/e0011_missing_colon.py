import numpy as np


# expect: error E0011 5:44
def reward_function(copter_pos, target_pos)
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: error E0011 8:15
    if d < 0.5
        bonus = 1.0
    # expect: error E0011 11:9
    else
        bonus = 0.0
    # the repair lets checking go on: this unknown name is reported too
    # expect: error E0101 15:20
    return bonus - dd
