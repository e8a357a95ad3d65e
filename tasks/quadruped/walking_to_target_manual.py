# Manual reward for quadruped/walking_to_target (the paper's R_manual), written
# from its formula: 10/(1+|p_xy - t_xy|) + 2[z > 0.5] + 0.5/(1+|v|) + action term.
# Fixes to the printed code: it measured the distance from the velocity instead
# of the position; and it subtracted its action term, which breaks this task's
# rule that every component is positive. The action term here is a bonus in
# [0, 0.1] that is largest for small actions (12 actions, each in [-1, 1]).
import numpy as np


def reward_function(robot_pos, robot_linvel, actions, target_pos):
    # closeness to the target in the ground plane
    distance = np.linalg.norm(robot_pos[0:2] - target_pos[0:2])
    distance_reward = 10.0 / (1.0 + distance)

    # bonus while the base is high enough, i.e. the robot has not fallen
    height_reward = 2.0 if robot_pos[2] > 0.5 else 0.0

    # bonus for moving calmly
    stability_reward = 0.5 / (1.0 + np.linalg.norm(robot_linvel))

    # bonus for small joint commands, never negative
    action_reward = 0.1 * np.clip(1.0 - np.sum(np.abs(actions)) / 12.0, 0.0, 1.0)

    total = distance_reward + height_reward + stability_reward + action_reward
    return total, {
        "distance_reward": distance_reward,
        "height_reward": height_reward,
        "stability_reward": stability_reward,
        "action_reward": action_reward,
    }
