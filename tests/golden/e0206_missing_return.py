import numpy as np


# expect: error E0206 5:5
def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    if d < 0.5:
        return 1.0
