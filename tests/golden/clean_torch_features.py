import torch


def compute_reward(copter_pos, target_pos, copter_linvels, actions):
    # torch style: batched subscripts and reductions over dim=-1
    planar_error = torch.norm(copter_pos[:, 0:2] - target_pos[:, 0:2], p=2, dim=-1)
    height_error = torch.abs(copter_pos[:, 2] - target_pos[:, 2])
    speed = copter_linvels.pow(2).sum(-1)
    effort = torch.sum(actions ** 2, dim=-1)
    reward = torch.exp(-planar_error) + torch.exp(-2.0 * height_error) \
        - 0.01 * speed - 0.001 * effort
    return reward
