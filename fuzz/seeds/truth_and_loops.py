import numpy as np


def reward_function(copter_pos, target_pos, actions, copter_angvels):
    inside = (copter_pos > target_pos - 0.5) & (copter_pos < target_pos + 0.5)
    outside = ~inside | np.logical_xor(copter_pos > 0.0, target_pos > 0.0)
    share = np.mean(np.where(inside, 1.0, 0.0)) - 0.1 * np.sum(outside)
    acc = 0.0
    for a in actions:
        acc += a * a
    for k, v in ((0, copter_angvels[0]), (1, copter_angvels[1])):
        acc -= 0.1 * k * v
    total: float = share - 0.01 * acc
    scale = bias = 0.5
    total *= 1.0 + bias
    total /= 1.0 + scale
    total -= np.linalg.norm(copter_pos - target_pos) // 1.0 + copter_pos[2] % 0.25
    x, y, z = copter_pos
    if not (0.8 <= z <= 3.0) or x != x:
        return -1.0, {"share": -1.0, "effort": -1.0}
    return total, {"share": share, "effort": -0.01 * acc}
