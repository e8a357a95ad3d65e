import numpy as np


# `self` as a parameter: E0103 (more specific than E0104), once
# expect: error E0103 6:21
def reward_function(self, copter_pos):
    d = np.linalg.norm(copter_pos - self.target_pos)
    return -d
