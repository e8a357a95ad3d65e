# Manual reward for quadruped/running (the paper's R_manual), written from the
# formula in the paper's body text: 1.5 vx + 0.2 [z >= 0.5] - 0.5 |y|/2 - 0.1 |yaw rate|.
# (The printed code differs from the text and never returns its result.)
import numpy as np


def reward_function(robot_pos, robot_linvel, robot_angvel):
    # reward forward speed along +x
    velocity_reward = 1.5 * robot_linvel[0]

    # bonus while the base is high enough, i.e. the robot has not fallen
    balance_reward = 0.2 if robot_pos[2] >= 0.5 else 0.0

    # penalty on sideways drift
    deviation_penalty = 0.5 * np.abs(robot_pos[1]) / 2.0

    # penalty on turning (yaw rate is the z component)
    yaw_penalty = 0.1 * np.abs(robot_angvel[2])

    total = velocity_reward + balance_reward - deviation_penalty - yaw_penalty
    return total, {
        "velocity_reward": velocity_reward,
        "balance_reward": balance_reward,
        "deviation_penalty": -deviation_penalty,
        "yaw_penalty": -yaw_penalty,
    }
