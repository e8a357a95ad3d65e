# Brackets nested exactly as deep as the limit (100) are accepted.
# (The reward ignores the target, which the task's success formulas name.)
# expect: warning W0303 4:5
def reward_function(copter_pos):
    z = copter_pos[2]
    return ((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((z))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))
