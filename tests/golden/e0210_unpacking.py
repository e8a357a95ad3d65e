def reward_function(copter_pos):
    # expect: error E0210 3:5
    x, y = copter_pos
    return x + y
