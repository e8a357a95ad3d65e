# Manual reward for quadcopter/wind_field (the paper's R_manual): the hovering
# reward plus a bonus of 1 while the forward speed stays at or below 0.5 m/s, so
# the copter does not race through the wind. As for hovering, the printed code's
# target_pos - target_pos is replaced by the copter's distance to the target.
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions, copter_linvels):
    # closeness to the target, 5 at the target and falling off with distance
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 5.0 / (1.0 + distance)

    # bonus for staying inside the height band named in the prompt
    height = copter_pos[2]
    height_reward = (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else 0.0)

    # bonus for a moderate forward speed
    wind_reward = 1.0 if copter_linvels[0] <= 0.5 else 0.0

    # penalty on spinning
    angular_penalty = 0.2 * np.sum(np.abs(copter_angvels))

    # the paper's action term, kept as published: it is largest for actions near 0
    action_penalty = 0.1 * (1.0 - np.sum(np.abs(actions)) / 2.0)

    total = distance_reward + height_reward + wind_reward - angular_penalty - action_penalty
    return total, {
        "distance_reward": distance_reward,
        "height_reward": height_reward,
        "wind_reward": wind_reward,
        "angular_penalty": -angular_penalty,
        "action_penalty": -action_penalty,
    }
