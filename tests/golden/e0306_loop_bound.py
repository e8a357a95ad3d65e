def reward_function(copter_pos, actions):
    total = 0.0
    # more than 64 iterations
    # expect: error E0306 5:14
    for i in range(1000):
        total = total + 0.001
    # not a range or a vector
    # expect: error E0306 9:14
    for a in "abc":
        total = total + 1.0
    return total + copter_pos[2] + actions[0]
