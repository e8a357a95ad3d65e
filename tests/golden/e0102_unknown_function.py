import numpy as np
import torch


def reward_function(copter_pos, target_pos, copter_angvels):
    # expect: error E0102 7:9
    d = np.linalg.normm(copter_pos - target_pos)
    # expect: error E0102 9:12
    spin = torch.normtorch(copter_angvels)
    # a method that values do not have
    # expect: error E0102 12:12
    return copter_pos.magnitude() - d - spin
