# A key that the task's group or dict constant does not declare: one error
# that lists the keys it has.
# task: tests/wild/tasks/isaacgym/franka_cube_stack.toml
import torch


def compute_franka_reward(states, reward_settings):
    # expect: error E0101 9:49
    lifted = states["cubeA_pos"][:, 2] - states["cubeA_height"]
    # expect: error E0101 11:37
    return lifted * reward_settings["r_lift"]
