# Manual reward for quadcopter/hovering (the paper's R_manual), written from its
# formula: 5/(1+d) + 1[0.8 <= z <= 3] - 0.2 sum|w| - 0.1 (1 - sum|a|/2), d the
# distance to the target. The printed code measured target_pos - target_pos
# (always zero); here d is the copter's distance to the target.
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    # closeness to the target, 5 at the target and falling off with distance
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 5.0 / (1.0 + distance)

    # bonus for staying inside the height band named in the prompt
    height = copter_pos[2]
    height_reward = (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else 0.0)

    # penalty on spinning
    angular_penalty = 0.2 * np.sum(np.abs(copter_angvels))

    # the paper's action term, kept as published: it is largest for actions near 0
    action_penalty = 0.1 * (1.0 - np.sum(np.abs(actions)) / 2.0)

    total = distance_reward + height_reward - angular_penalty - action_penalty
    return total, {
        "distance_reward": distance_reward,
        "height_reward": height_reward,
        "angular_penalty": -angular_penalty,
        "action_penalty": -action_penalty,
    }
