# task: tests/wild/tasks/isaacgym/anymal.toml
# The torch forms of a per-env scalar that scales a vector or a matrix:
# `unsqueeze(-1)` and `[:, None]` for a (num_envs, k) vector,
# `unsqueeze(-1).unsqueeze(-1)` for a (num_envs, rows, cols) matrix.
import torch


def compute_reward(root_states, commands, contact_forces, episode_lengths):
    speed = torch.norm(root_states[:, 7:10], dim=-1)
    scaled = speed.unsqueeze(-1) * commands + speed[:, None] * commands
    forces = speed.unsqueeze(-1).unsqueeze(-1) * contact_forces
    total = torch.sum(scaled, dim=-1) + torch.sum(forces[:, 4, :], dim=-1)
    return total + 0.001 * episode_lengths
