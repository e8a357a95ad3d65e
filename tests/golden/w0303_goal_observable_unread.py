# task: quadruped/velocity_tracking
import numpy as np


# The task is to track target_vel, which its success formula reads; this
# reward only rewards speed, so the policy never learns the target.
# expect: warning W0303 8:5
def reward_function(robot_pos, robot_linvel):
    speed = robot_linvel[0]
    upright = 1.0 if robot_pos[2] >= 0.5 else 0.0
    return speed + upright
