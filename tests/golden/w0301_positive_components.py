# task: quadruped/walking_to_target
import numpy as np


def reward_function(robot_pos, target_pos, actions):
    distance_reward = np.exp(-np.linalg.norm(robot_pos - target_pos))
    action_penalty = 0.01 * np.sum(np.square(actions))
    # the task allows only non-negative components
    # expect: warning W0301 10:31
    total = distance_reward - action_penalty
    return total
