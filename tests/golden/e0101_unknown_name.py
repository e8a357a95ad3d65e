import numpy as np


def reward_function(copter_pos, target_pos):
    # a misspelled observable (suggested), and a name that is nowhere
    # expect: error E0101 7:37
    d = np.linalg.norm(copter_pos - target_poss)
    # expect: error E0101 9:17
    return -d * weight
    # the misspelling leaves the parameter unread
    # expect: warning W0101 4:33
