import numpy as np


def reward_function(copter_pos, target_pos, copter_linvels, copter_rot):
    dist = np.linalg.norm(copter_pos - target_pos)
    near = 1.0 / (1.0 + dist)
    r = near
    r = r - 0.1 * np.dot(copter_linvels, copter_linvels)
    upright = copter_rot[0] ** 2 + copter_rot[3] ** 2 - copter_rot[1] ** 2 - copter_rot[2] ** 2
    height = -abs(copter_pos[2] - target_pos[2])
    stay = (dist < 0.2) * 2.0
    return r + 0.5 * upright + height + stay - 0.05 * np.cross(copter_pos, target_pos)[2]
