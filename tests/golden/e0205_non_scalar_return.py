def reward_function(copter_pos, target_pos):
    # expect: error E0205 3:12
    return copter_pos - target_pos
