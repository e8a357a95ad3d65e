# Manual reward for quadruped/velocity_tracking (the paper's R_manual), written
# from its formula: 2/(1+|v_xy - v*_xy|) + [z >= h] - 0.1 q_1. Fixes to the
# printed code: it called torch.normtorch.norm on an undefined target_seppd
# (read: the target velocity); its height threshold 0.05 is read as the task's
# 0.5; and its penalty on the signed quaternion component x rewarded tilting one
# way, so the penalty here is on its magnitude.
import numpy as np


def reward_function(robot_pos, robot_rot, robot_linvel, target_vel):
    # closeness to the target velocity in the ground plane
    speed_deviation = np.linalg.norm(robot_linvel[0:2] - target_vel[0:2])
    velocity_reward = 2.0 / (1.0 + speed_deviation)

    # bonus while the base is high enough, i.e. the robot has not fallen
    balance_reward = 1.0 if robot_pos[2] >= 0.5 else 0.0

    # penalty on rolling (quaternion order w, x, y, z: index 1 is x)
    rotation_penalty = 0.1 * np.abs(robot_rot[1])

    total = velocity_reward + balance_reward - rotation_penalty
    return total, {
        "velocity_reward": velocity_reward,
        "balance_reward": balance_reward,
        "rotation_penalty": -rotation_penalty,
    }
