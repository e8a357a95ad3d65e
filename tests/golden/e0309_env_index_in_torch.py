# In torch code an observable is a (num_envs, k) tensor, so `x[2]` is
# environment 2, not component 2: read per environment it would silently mean
# something else. One error each (with `x[:, 2]` as the fix); a vector made of
# literals has no batch axis, and its `v[2]` stays component 2.
# task: examples/isaacgym/quadcopter.toml
import torch


def compute_quadcopter_reward(root_positions, root_linvels, root_angvels, dof_positions):
    up = torch.tensor([0.0, 0.0, 1.0], device=root_positions.device)
    # expect: error E0309 12:14
    height = root_positions[2]
    # expect: error E0309 14:14
    planar = root_linvels[0:2]
    # expect: error E0309 16:14
    joints = dof_positions[[0, 2]]
    spin = root_angvels.clone()
    # expect: error E0309 19:5
    spin[2] = 0.0
    tilt = torch.sum(root_angvels[:, 0:2] * up[0:2], dim=-1)
    return height + torch.sum(planar + joints, dim=-1) + spin[:, 0] + tilt * up[2]
