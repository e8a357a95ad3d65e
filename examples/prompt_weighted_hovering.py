# A mis-weighted reward for quadcopter/hovering whose wrong weights are numbers
# the task's prompt also uses: the spin penalty 2.0 and the effort penalty 3.0
# (the prompt's target height is z = 2 and its height band 0.8 .. 3.0). Both
# penalties swamp the weak distance term, so PPO learns to leave the flight
# box early: the episode ends and the penalties stop. The height band itself
# is written as the prompt says, and stays as it is when the weights are tuned.
import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    # closeness to the target: 1 at the target, half of that a metre away
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 1.0 / (1.0 + distance)

    # a bonus for staying inside the prompt's height band
    height = copter_pos[2]
    band_reward = 1.0 if 0.8 <= height <= 3.0 else 0.0

    # penalties on spinning and on effort: both far too heavy
    spin_penalty = 2.0 * np.sum(np.abs(copter_angvels))
    effort_penalty = 3.0 * np.sum(np.abs(actions))

    total = distance_reward + band_reward - spin_penalty - effort_penalty
    return total, {
        "distance_reward": distance_reward,
        "band_reward": band_reward,
        "spin_penalty": -spin_penalty,
        "effort_penalty": -effort_penalty,
    }
