# A deliberately mis-weighted reward for quadcopter/hovering, the input of
# scripts/reproduce-tune. It has the terms of the manual reward, but the spin
# penalty is thirty times too heavy (6.0 instead of 0.2): while the policy is
# still exploring, the copter tumbles and every step costs far more than being
# near the target earns, so the cheapest thing to learn is to drop out of the
# flight box and end the episode. `rewardc tune` should find weights that fly.
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    # closeness to the target, largest at the target
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 50.0 / (1.0 + distance)

    # bonus for staying inside the height band named in the prompt
    height = copter_pos[2]
    height_reward = (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else 0.0)

    # penalty on spinning: far too heavy
    angular_penalty = 6.0 * np.sum(np.abs(copter_angvels))

    # a small penalty on effort
    action_penalty = 0.1 * np.sum(np.abs(actions)) / 2.0

    total = distance_reward + height_reward - angular_penalty - action_penalty
    return total, {
        "distance_reward": distance_reward,
        "height_reward": height_reward,
        "angular_penalty": -angular_penalty,
        "action_penalty": -action_penalty,
    }
