# expect: error E0105 2:8
import os
# expect: error E0105 4:6
from scipy.spatial.transform import Rotation
import numpy as np


def reward_function(copter_pos, target_pos):
    return -np.linalg.norm(copter_pos - target_pos)
