def reward_function(copter_pos):
    total = 0.0
    i = 0
    # the loop is rejected as a whole; its body still reads `i` and `copter_pos`
    # expect: error E0301 6:5
    while i < 3:
        total = total + copter_pos[i]
        i = i + 1
    return total
