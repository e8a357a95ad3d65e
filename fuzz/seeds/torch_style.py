import torch


def reward_function(copter_pos, target_pos, copter_linvels, actions, copter_rot):
    diff = target_pos[:, 0:3] - copter_pos[..., 0:3]
    dist = torch.norm(diff, p=2, dim=-1)
    speed = copter_linvels.pow(2).sum(dim=-1).sqrt()
    effort = torch.clamp(actions.abs(), min=0.0, max=1.0).mean(dim=1)
    best, where = torch.max(torch.abs(diff), dim=-1)
    up = copter_rot[:, 0] ** 2 - copter_rot[:, 1] ** 2
    near = torch.exp(-dist) * torch.sigmoid(up) + torch.relu(1.0 - speed)
    bonus = torch.where(dist < 0.2, torch.ones_like(dist), torch.zeros_like(dist))
    return near + bonus - 0.1 * effort - 0.01 * best + 0.0 * where
