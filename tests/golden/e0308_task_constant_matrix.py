# A task constant a reward cannot read yet (a matrix): one error that says
# what it is; the task's numbers, vectors and dicts are read.
# task: tests/wild/tasks/legged_gym/anymal_c_flat.toml
import torch


# expect: error E0308 8:36
def compute_limits_reward(dof_pos, dof_pos_limits, dt):
    return torch.sum(dof_pos ** 2, dim=-1) * dt
