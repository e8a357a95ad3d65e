import torch


def reward_function(copter_pos, target_pos):
    d = torch.norm(copter_pos - target_pos, p=2, dim=-1)
    # expect: error E0204 7:32
    return -torch.sum(d.abs(), axes=-1)
