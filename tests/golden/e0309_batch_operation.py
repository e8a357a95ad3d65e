# Torch code that reshapes or multiplies the whole batch of environments has
# no per-environment meaning: one error for each such call, with what it
# computes per environment.
# task: examples/isaacgym/quadcopter.toml
import torch


@torch.jit.script
def compute_quadcopter_reward(root_positions, root_linvels, root_angvels):
    num_envs = 16
    # expect: error E0309 12:13
    align = torch.bmm(root_positions.view(num_envs, 1, 3), root_linvels.view(num_envs, 3, 1))
    # expect: error E0309 14:14
    spread = root_angvels.reshape(-1, 3)
    # expect: error E0309 16:13
    first = torch.norm(root_positions, dim=-1).unsqueeze(0)
    return align + spread + first
