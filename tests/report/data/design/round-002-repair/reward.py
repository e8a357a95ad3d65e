import numpy as np

def reward_function(copter_pos, copter_rot, target_pos, copter_angvels, actions, copter_linvels):
    # closeness to the target: 1 at the target, falling off with distance
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 1.0 / (1.0 + distance)

    # stay between the allowed heights
    height = copter_pos[2]
    height_bonus = 0.5 if 0.8 <= height <= 3.0 else 0.0

    # settle down: penalise speed and spin
    speed_penalty = 0.5 * np.linalg.norm(copter_linvels)
    spin_penalty = 0.1 * np.sum(np.abs(copter_angvels))

    total = distance_reward + height_bonus - speed_penalty - spin_penalty
    return total, {"distance": distance_reward, "height": height_bonus,
                   "speed": -speed_penalty, "spin": -spin_penalty}
