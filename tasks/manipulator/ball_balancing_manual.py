# Manual reward for manipulator/ball_balancing, written from the upstream
# FrankaBallBalancing reward: 10/(1+d) + 5/(1+|v_ball|) + 1/(1+|q - q0|) + [z > 0.4],
# d the ball's distance to the tray centre and q0 the tray's start orientation,
# which is (1, 0, 0, 0) by this task's definition of tray_rot.
import numpy as np


def reward_function(ball_pos, ball_vel, tray_pos, tray_rot):
    # closeness of the ball to the tray's centre
    distance = np.linalg.norm(tray_pos - ball_pos)
    center_reward = 10.0 / (1.0 + distance)

    # reward for a ball at rest
    velocity_reward = 5.0 / (1.0 + np.linalg.norm(ball_vel))

    # reward for keeping the tray in its start orientation (w, x, y, z order)
    rotation_difference = np.sqrt(
        np.square(tray_rot[0] - 1.0)
        + np.square(tray_rot[1])
        + np.square(tray_rot[2])
        + np.square(tray_rot[3])
    )
    rotation_reward = 1.0 / (1.0 + rotation_difference)

    # bonus while the ball is still up at tray height
    alive_reward = 1.0 if ball_pos[2] > 0.4 else 0.0

    total = center_reward + velocity_reward + rotation_reward + alive_reward
    return total, {
        "center_reward": center_reward,
        "velocity_reward": velocity_reward,
        "rotation_reward": rotation_reward,
        "alive_reward": alive_reward,
    }
