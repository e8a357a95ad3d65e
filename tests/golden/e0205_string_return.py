def reward_function(copter_pos):
    # expect: error E0205 3:12
    return "hover"
    # expect: warning W0101 1:21
