import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    if d < 0.5:
        bonus = 1.0
    # expect: error E0009 9:3
  else:
        bonus = 0.0
    return bonus - d
