# In torch code a per-env scalar is a (num_envs,) tensor and a vector a
# (num_envs, 3) one: torch does not multiply them per environment (a shape
# error, or the wrong axis with three envs). rewardc computes the product per
# environment and warns; `unsqueeze(-1)` and `[:, None]` are the torch forms.
import torch


def compute_reward(copter_pos, target_pos, copter_linvels):
    distance = torch.norm(copter_pos - target_pos, dim=-1)
    # expect: warning W0207 11:12
    pull = distance * (target_pos - copter_pos)
    # expect: warning W0207 13:12
    push = copter_linvels / (1.0 + distance)
    fixed = distance.unsqueeze(-1) * (target_pos - copter_pos)
    indexed = distance[:, None] * copter_linvels
    ellipsis = (1.0 + distance)[..., None] * copter_linvels
    return -torch.sum(pull * fixed + push, dim=-1) - torch.norm(indexed + ellipsis, dim=-1)
