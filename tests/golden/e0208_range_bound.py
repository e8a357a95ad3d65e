def reward_function(copter_pos, actions):
    n = actions[0]
    total = 0.0
    # expect: error E0208 5:20
    for i in range(n):
        total = total + copter_pos[i]
    return total
