import numpy as np

# a module-level constant is fine; declaring it global is not
step = 0


def reward_function(copter_pos, target_pos):
    # expect: error E0301 9:5
    global step
    return -np.linalg.norm(copter_pos - target_pos)
