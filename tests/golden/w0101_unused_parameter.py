import numpy as np


# expect: warning W0101 5:45
def reward_function(copter_pos, target_pos, copter_angvels):
    return -np.linalg.norm(copter_pos - target_pos)
