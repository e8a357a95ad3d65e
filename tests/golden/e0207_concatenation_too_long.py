# A concatenation or a stack longer than an observable may be (1024
# components) is one error that gives the limit and the length.
# task: tests/wild/tasks/isaacgym/humanoid.toml
import torch


def compute_humanoid_reward(obs_buf, actions):
    # expect: error E0207 9:14
    joined = torch.cat([obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf,
                        obs_buf, obs_buf], dim=-1)
    # expect: error E0207 12:12
    rows = torch.stack([obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf, obs_buf,
                        obs_buf, obs_buf], dim=1)
    return torch.sum(joined, dim=-1) + torch.sum(rows) + torch.sum(actions, dim=-1)
