def ping(x):
    return pong(x) + 1.0


def pong(x):
    # expect: error E0108 7:12
    return ping(x) * 0.5


def reward_function(copter_pos):
    return ping(copter_pos[2])
