from math import pi, e, sqrt
from numpy import linalg, clip, full_like, zeros_like
import numpy as np

SCALE = 2.0
LOW = 0.8
HIGH = 3.0


def band(z, low=LOW, high=HIGH):
    if z < low:
        return (z - low) * SCALE
    elif z > high:
        return (high - z) * SCALE
    return 0.0


def scaled(a, b=1.0):
    if a > b:
        return a * b
    return a - b


def reward_function(copter_pos, target_pos, copter_rot):
    d = linalg.norm(copter_pos - target_pos)
    near = scaled(d, b=e) + scaled(b=0.5, a=d)
    ones = full_like(copter_pos, 1.0) + zeros_like(target_pos)
    fill = full_like(copter_pos, target_pos)
    tilt = 2.0 * np.arccos(clip(abs(copter_rot[0]), 0.0, 1.0)) / pi
    total = -near + band(copter_pos[2]) - tilt + sqrt(abs(fill[1])) * 0.0 + np.sum(ones) * 0.01
    return total, {"near": -near, "height": band(copter_pos[2], high=2.5), "tilt": -tilt}
