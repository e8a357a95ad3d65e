def reward_function(copter_pos):
    # expect: error E0301 3:5
    assert copter_pos[2] > 0.0
    total = 0.0
    for i in range(3):
        total = total + copter_pos[i]
        # expect: error E0301 8:9
        break
    return total
