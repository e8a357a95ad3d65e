# torch.mean without `dim` reduces over the batch in torch code, and is the
# value itself per environment: the two meanings differ, so a warning says so.
import torch


def compute_reward(copter_pos, target_pos, actions):
    distance = torch.norm(copter_pos - target_pos, dim=-1)
    # expect: warning W0206 9:26
    centred = distance - torch.mean(distance)
    # expect: warning W0206 11:21
    effort = 0.01 * torch.sum(actions ** 2)
    return centred - effort
