# Per-environment matrices and index lists as legged_gym's reward terms read
# them: rows picked by a task's index list, a column by a constant, reductions
# along one axis, a vector combined with every row; torch.stack and torch.cat
# of per-env values. Unused imports of other modules are only warned about.
# task: tests/wild/tasks/legged_gym/anymal_c_flat.toml
import torch
# expect: warning W0105 8:8
import os


def compute_reward(dof_pos, base_lin_vel, contact_forces, feet_indices,
                   penalised_contact_indices, dof_pos_limits, dt: float):
    # a constant (12 x 2) matrix: column 0 holds each joint's lower limit
    below = -(dof_pos - dof_pos_limits[:, 0]).clip(max=0.0)
    above = (dof_pos - dof_pos_limits[:, 1]).clip(min=0.0)
    limits = torch.sum(below + above, dim=1)
    # a batched (num_envs x 17 x 3) tensor: the feet's rows, the z column
    feet_z = contact_forces[:, feet_indices, 2]
    contact = feet_z > 1.0
    air = torch.sum(1.0 * ~contact, dim=1)
    touching = torch.norm(contact_forces[:, penalised_contact_indices, :], dim=-1) > 0.1
    collision = torch.sum(1.0 * touching, dim=1)
    vertical = contact_forces[:, feet_indices, :] * torch.tensor([0.0, 0.0, 1.0])
    push = torch.sum(torch.abs(vertical), dim=-1).mean(dim=-1)
    column_sums = torch.sum(contact_forces[..., 0:2], dim=1)
    # scalars side by side, vectors end to end, vectors as rows and as columns
    planar = torch.stack([base_lin_vel[:, 0], base_lin_vel[:, 1]], dim=-1)
    joined = torch.cat([planar, dof_pos[:, 0:2]], dim=-1)
    rows = torch.stack([dof_pos[:, 0:3], dof_pos[:, 3:6]], dim=1)
    cols = torch.stack([dof_pos[:, 0:3], dof_pos[:, 3:6]], dim=-1)
    spread = torch.sum(torch.square(rows), dim=-1)[:, 1] - torch.sum(cols, dim=1)[:, 0]
    speed = torch.exp(-torch.sum(torch.square(joined), dim=-1) / 0.25)
    total = (speed - 10.0 * dt * limits + 0.1 * air - collision - 1e-3 * push
             + 1e-2 * spread + 1e-4 * column_sums[:, 1])
    return total, {"speed": speed, "limits": limits, "air": air, "collision": collision,
                   "push": push, "spread": spread}
