def reward_function(copter_pos, actions):
    # expect: error E0305 3:8
    if actions is None:
        return 0.0
    # expect: error E0305 6:14
    inside = 2.0 in copter_pos
    # expect: error E0305 8:14
    scaled = actions << 1
    return scaled + inside
