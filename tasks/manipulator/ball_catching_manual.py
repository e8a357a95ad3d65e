# Manual reward for manipulator/ball_catching, written from the upstream
# FrankaBallCatching reward: 1/(1+100 d) + 1/(1+100 |v_ball|) + 0.5 [d < 0.03],
# d the ball's distance to the container's centre. Upstream also had a rotation
# term with weight 0 (dropped) and a 0.01-weighted action penalty, dropped
# because the actions are not an observable of this task.
import numpy as np


def reward_function(ball_pos, ball_vel, container_pos):
    # closeness of the ball to the container's centre
    distance = np.linalg.norm(container_pos - ball_pos)
    center_reward = 1.0 / (1.0 + 100.0 * distance)

    # reward for a ball at rest (caught, not bouncing)
    velocity_reward = 1.0 / (1.0 + 100.0 * np.linalg.norm(ball_vel))

    # bonus while the ball sits in the container
    caught_reward = 0.5 if distance < 0.03 else 0.0

    total = center_reward + velocity_reward + caught_reward
    return total, {
        "center_reward": center_reward,
        "velocity_reward": velocity_reward,
        "caught_reward": caught_reward,
    }
