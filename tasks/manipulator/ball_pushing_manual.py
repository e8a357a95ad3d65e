# Manual reward for manipulator/ball_pushing, written from the upstream
# FrankaBallPushing reward: 10 (1 - tanh(3 d_xy)) + 100 [d_xy < 0.1 and z < 0.38],
# d_xy the ball's distance to the hole in the ground plane. The distance term is
# withheld once the ball has rolled past the hole. Upstream terms with weight 0
# (and those using quantities this task does not observe) are left out.
import numpy as np


def reward_function(ball_pos, hole_pos):
    # closeness of the ball to the hole in the ground plane, in [0, 1]
    distance_xy = np.linalg.norm(hole_pos[0:2] - ball_pos[0:2])
    distance_reward = 1.0 - np.tanh(3.0 * distance_xy)

    # no closeness reward once the ball is beyond the hole (the push goes along +x)
    distance_reward = 0.0 if ball_pos[0] > hole_pos[0] else distance_reward

    # large bonus once the ball has dropped into the hole
    in_hole = 1.0 if distance_xy < 0.1 and ball_pos[2] < 0.38 else 0.0

    total = 10.0 * distance_reward + 100.0 * in_hole
    return total, {
        "distance_reward": 10.0 * distance_reward,
        "hole_bonus": 100.0 * in_hole,
    }
