"""In an unrolled loop, a warning about a value holds only when every
iteration raises it: `i == 0` is true in one iteration and false in the
others, so it is not reported; a condition constant in every iteration is."""
import numpy as np


def reward_function(copter_pos, target_pos):
    total = 0.0
    for i in range(3):
        if i == 0:
            total += copter_pos[i]
        # expect: warning W0204 13:12
        if np.linalg.norm(target_pos) >= 0:
            total -= target_pos[i] * i
    return total
