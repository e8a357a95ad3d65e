import numpy as np


# expect: error E0012 5:1
reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    return -d
