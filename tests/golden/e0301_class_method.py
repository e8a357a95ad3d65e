# A reward written as a method of a class: one error that names the class and
# the method, rather than "no reward function is defined".
import torch


# expect: error E0301 7:1
class QuadcopterReward:
    def __init__(self, scale):
        self.scale = scale

    def compute_reward(self, copter_pos, target_pos):
        return -self.scale * torch.norm(copter_pos - target_pos, dim=-1)
