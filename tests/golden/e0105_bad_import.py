# A module outside the language that the reward uses is an error at its import.
# expect: error E0105 3:8
import os
# expect: error E0105 5:6
from scipy.spatial.transform import Rotation
import numpy as np


def reward_function(copter_pos, target_pos, copter_rot):
    tilt = Rotation.from_quat(copter_rot).magnitude()
    return -np.linalg.norm(copter_pos - target_pos) - tilt + float(os.cpu_count())
