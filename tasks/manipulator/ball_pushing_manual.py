# Manual reward for manipulator/ball_pushing, written from the paper's printed
# manual reward (the upstream FrankaBallPushing reward with the weights the
# paper prints): 10 (1 - tanh(3 d_xy)) - 1 unmoved + 100 [d_xy < 0.1 and z < 0.38]
# - 10 [z < 0.38] + 1 / (1 + d_gb^2) - 0.1 tanh(3 d_xy), d_xy the ball's
# distance to the hole in the ground plane, d_gb the gripper's distance to the
# ball, unmoved = tanh(15 (0.3 - s)) while the ball is less than s = 0.3 m from
# where it started. The distance term is withheld once the ball has rolled past
# the hole. The printed action term, 0.1 (1 - tanh(sum a^2 / 2.5)), is left out:
# the actions are not an observable of this task. docs/fidelity-arm.md says
# why these terms and not upstream's code weights (10 and 100 only).
import numpy as np


def reward_function(ball_pos, hole_pos, gripper_pos, ball_start_pos):
    # closeness of the ball to the hole in the ground plane, in [0, 1]
    distance_xy = np.linalg.norm(hole_pos[0:2] - ball_pos[0:2])
    distance_reward = 1.0 - np.tanh(3.0 * distance_xy)

    # no closeness reward once the ball is beyond the hole (the push goes along +x)
    distance_reward = 0.0 if ball_pos[0] > hole_pos[0] else distance_reward

    # penalty while the ball is still near where it started
    moved = np.linalg.norm(ball_pos[0:2] - ball_start_pos[0:2])
    unmoved_penalty = np.tanh(15.0 * (0.3 - moved)) if moved < 0.3 else 0.0

    # the gripper near the ball
    gripper_distance = np.linalg.norm(gripper_pos - ball_pos)
    gripper_reward = 1.0 / (1.0 + gripper_distance**2)

    # large bonus once the ball has dropped into the hole
    in_hole = 1.0 if distance_xy < 0.1 and ball_pos[2] < 0.38 else 0.0

    # the ball below the table top anywhere but the hole's centre
    falling_penalty = 10.0 if distance_xy > 0.001 and ball_pos[2] < 0.38 else 0.0

    distance_penalty = np.tanh(3.0 * distance_xy)

    total = (
        10.0 * distance_reward
        - unmoved_penalty
        + 100.0 * in_hole
        - falling_penalty
        + gripper_reward
        - 0.1 * distance_penalty
    )
    return total, {
        "distance_reward": 10.0 * distance_reward,
        "unmoved_penalty": -unmoved_penalty,
        "hole_bonus": 100.0 * in_hole,
        "falling_penalty": -falling_penalty,
        "gripper_reward": gripper_reward,
        "distance_penalty": -0.1 * distance_penalty,
    }
