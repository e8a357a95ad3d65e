import numpy as np


def reward_function(copter_pos, target_pos, actions):
    d = np.linalg.norm(copter_pos - target_pos)
    # expect: warning W0102 7:5
    action_penalty = 0.1 * np.sum(np.square(actions))
    # overwritten before it is read
    # expect: warning W0102 10:5
    bonus = 1.0
    bonus = 2.0 if d < 0.5 else 0.0
    return bonus - d
