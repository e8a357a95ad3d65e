def reward_function(copter_pos, actions):
    # the parameters are read inside the comprehensions: no W0101
    # expect: error E0303 4:19
    penalty = sum([a * a for a in actions])
    # expect: error E0303 6:18
    height = max(p for p in copter_pos)
    return height - penalty
