# Shapes of per-env matrices: a vector combines with each row only when it is
# as long as a row; stack needs values of one shape; an index list must stay
# within the vector. (torch.cat of per-env scalars joins their batches: E0309.)
# task: tests/wild/tasks/legged_gym/anymal_c_flat.toml
import torch


def compute_reward(base_lin_vel, dof_pos, contact_forces, feet_indices):
    # expect: error E0201 10:14
    tilted = contact_forces * dof_pos[:, 0:4]
    # expect: error E0201 12:45
    pair = torch.stack([base_lin_vel[:, 0], base_lin_vel], dim=-1)
    # expect: error E0309 14:64
    flat = torch.cat([base_lin_vel[:, 0], base_lin_vel[:, 1]], dim=-1)
    # expect: error E0202 16:23
    legs = dof_pos[:, feet_indices]
    return torch.sum(tilted) + torch.sum(pair) + torch.sum(flat) + torch.sum(legs)
