    # Every line of this file is indented by four spaces, as a function cut
    # out of a class is: the first line's indentation is the file's margin,
    # not an unexpected indent.
    # task: quadcopter/hovering
    import numpy as np

    def reward_function(copter_pos, target_pos):
        distance = np.linalg.norm(copter_pos - target_pos)
        return 1.0 / (1.0 + distance)
