import numpy as np

def reward_function(copter_pos, copter_rot, target_pos, copter_angvels, actions, copter_linvels):
    # closeness to the target, steeper near it
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 3.0 / (1.0 + 2.0 * distance)

    # staying airborne inside the band earns reward every step
    height = copter_pos[2]
    alive_bonus = 1.0 if 0.8 <= height <= 3.0 else 0.0

    # tilt: the body z axis leaving the vertical; its z component is
    # 1 - 2 (x^2 + y^2), so x^2 + y^2 is 0 when level and grows with tilt
    w, x, y, z = copter_rot[0], copter_rot[1], copter_rot[2], copter_rot[3]
    tilt_penalty = x * x + y * y

    # gentle damping
    speed_penalty = 0.02 * np.linalg.norm(copter_linvels)
    spin_penalty = 0.05 * np.sum(np.abs(copter_angvels))

    total = distance_reward + alive_bonus - tilt_penalty - speed_penalty - spin_penalty
    return total, {"distance": distance_reward, "alive": alive_bonus, "tilt": -tilt_penalty,
                   "speed": -speed_penalty, "spin": -spin_penalty}
