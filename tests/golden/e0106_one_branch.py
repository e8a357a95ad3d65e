import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    if d < 0.5:
        bonus = 1.0
    # `bonus` is unassigned when d >= 0.5
    # expect: error E0106 10:12
    return bonus - d
