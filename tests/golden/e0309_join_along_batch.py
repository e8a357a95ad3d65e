# torch.stack / torch.cat along dim 0 join the batch of environments (an
# observable's value is (num_envs, ...)): one error each; so is a matrix index
# that picks environments.
# task: tests/wild/tasks/legged_gym/anymal_c_flat.toml
import torch


def compute_reward(base_lin_vel, dof_pos, contact_forces):
    # expect: error E0309 10:14
    planar = torch.stack([base_lin_vel[:, 0], base_lin_vel[:, 1]])
    # expect: error E0309 12:60
    joined = torch.cat([dof_pos[:, 0:2], dof_pos[:, 4:6]], dim=0)
    # expect: error E0309 14:28
    first = contact_forces[0, 4, 2]
    return torch.sum(planar * joined, dim=-1) + first
