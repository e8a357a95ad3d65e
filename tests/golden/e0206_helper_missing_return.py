import numpy as np


def part(z):
    if z > 0:
        return z


def reward_function(copter_pos):
    # a helper that falls off its end returns None there
    # expect: error E0206 12:12
    return part(copter_pos[0]) + 1.0
