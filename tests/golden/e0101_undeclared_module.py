def reward_function(copter_pos, target_pos):
    # numpy was never imported
    # expect: error E0101 4:12
    return -np.linalg.norm(copter_pos - target_pos)
