"""Two nested loops of 64 iterations with a short body unroll to about 33,000
checked expressions, within the checker's budget (E0306 is for more). The
loop variables are 0 in the first iteration, but `j * ...` is not "multiplied
by zero" for the loop as a whole: no diagnostics."""
import numpy as np


def reward_function(copter_pos, target_pos):
    total = 0.0
    for i in range(64):
        for j in range(64):
            total += j * (copter_pos[0] - target_pos[i % 3])
    return -np.abs(total) * 1e-6
