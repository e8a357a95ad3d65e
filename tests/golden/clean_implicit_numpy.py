# The conventional aliases (np, torch, math) work without an import, as in
# the paper's prompts.
def reward_function(copter_pos, target_pos):
    return -np.linalg.norm(copter_pos - target_pos) + math.exp(-copter_pos[2])
