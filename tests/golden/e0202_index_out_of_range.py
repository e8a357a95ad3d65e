def reward_function(copter_pos, actions):
    # expect: error E0202 3:20
    z = copter_pos[3]
    # expect: error E0202 5:17
    a = actions[-5]
    return z + a
