# A task constant a reward cannot read yet (a dict of named numbers): one
# error that says what it is; the task's numbers and vectors are read.
# task: tests/wild/tasks/isaacgym/anymal.toml
import torch


# expect: error E0308 8:40
def compute_anymal_reward(root_states, rew_scales, max_episode_length):
    return torch.sum(root_states[:, 7:9] ** 2, dim=-1) / max_episode_length
