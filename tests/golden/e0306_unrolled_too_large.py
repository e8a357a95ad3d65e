import numpy as np


def reward_function(copter_pos):
    total = 0.0
    # three nested loops of 64: 262,144 copies of the body, over the budget of 50,000 expressions
    # expect: error E0306 8:5
    for i in range(64):
        for j in range(64):
            for k in range(64):
                total += copter_pos[0] * (i + 1) + j * k
    return total
