def reward_function(copter_pos, actions):
    i = 1 if actions[0] > 0.0 else 2
    # expect: error E0208 4:23
    return copter_pos[i]
