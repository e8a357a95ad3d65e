# Imports of modules outside the language that nothing uses (left over from
# the task file the reward was cut out of) change nothing: a warning each.
# expect: warning W0105 4:8
import os
# expect: warning W0105 6:6
from isaacgym import gymapi, gymtorch
import numpy as np


def reward_function(copter_pos, target_pos):
    return -np.linalg.norm(copter_pos - target_pos)
