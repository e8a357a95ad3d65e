# Manual reward for quadcopter/velocity_tracking (the paper's R_manual), written
# from its formula: 3/(1+|v* - v|) + 0.5/(1+|z - 1|) - 0.1 sum|w| - 0.05 (1 - sum|a|/2).
import numpy as np


def reward_function(copter_pos, target_vel, copter_angvels, actions, copter_linvels):
    # closeness to the target velocity
    velocity_deviation = np.linalg.norm(target_vel - copter_linvels)
    velocity_reward = 3.0 / (1.0 + velocity_deviation)

    # closeness to the 1 m cruising height
    height_deviation = np.abs(copter_pos[2] - 1.0)
    height_reward = 0.5 / (1.0 + height_deviation)

    # penalty on spinning
    angular_penalty = 0.1 * np.sum(np.abs(copter_angvels))

    # the paper's action term, kept as published: it is largest for actions near 0
    action_penalty = 0.05 * (1.0 - np.sum(np.abs(actions)) / 2.0)

    total = velocity_reward + height_reward - angular_penalty - action_penalty
    return total, {
        "velocity_reward": velocity_reward,
        "height_reward": height_reward,
        "angular_penalty": -angular_penalty,
        "action_penalty": -action_penalty,
    }
