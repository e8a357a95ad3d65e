import numpy as np


# expect: error E0104 5:33
def reward_function(copter_pos, goal_position, scale=2.0):
    d = np.linalg.norm(copter_pos - goal_position)
    return -scale * d
