# torch.cat may make a vector as long as an observable may be (1024
# components), here 3 x 108 + 21 = 345.
# task: tests/wild/tasks/isaacgym/humanoid.toml
import torch


def compute_humanoid_reward(obs_buf, actions):
    joined = torch.cat([obs_buf, obs_buf * 0.5, obs_buf * 0.25, actions], dim=-1)
    return -torch.sum(joined * joined, dim=-1) * 0.001
