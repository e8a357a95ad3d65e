import torch


def reward_function(copter_pos, target_pos):
    # dim=0 would reduce over the batch of environments; the keyword is the culprit
    # expect: error E0204 7:50
    d = torch.norm(copter_pos - target_pos, p=2, dim=0)
    return -d
