# Observables the task declares in a group are read as a dict of tensors
# (`states["cubeA_pos"]`), a dict constant by its keys
# (`reward_settings["r_dist_scale"]`), as IsaacGymEnvs' Franka cube stacking
# writes them.
# task: tests/wild/tasks/isaacgym/franka_cube_stack.toml
import torch


@torch.jit.script
def compute_franka_reward(states, reward_settings):
    d = torch.norm(states["cubeA_pos_relative"], dim=-1)
    height = states["cubeA_pos"][:, 2] - reward_settings["table_height"]
    lifted = (height - states["cubeA_size"]) > 0.04
    bonus = reward_settings["r_lift_scale"] * states["cubeB_size"]
    dist = reward_settings["r_dist_scale"] * (1 - torch.tanh(10.0 * d))
    return dist + lifted + bonus
