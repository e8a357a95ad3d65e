# Per-environment matrices in numpy code, which holds one environment's
# values: rows by an index list, a column by a slice of rows or by `[:, j]` (numpy's
# column j: only torch code has a batch axis in front), reductions along either
# axis, np.stack of vectors as rows or as columns, np.concatenate of vectors.
# task: tests/wild/tasks/legged_gym/anymal_c_flat.toml
import numpy as np


def reward_function(contact_forces, dof_pos, base_lin_vel, feet_indices, dof_pos_limits):
    feet = contact_forces[feet_indices]
    feet_z = contact_forces[feet_indices, 2]
    heights = contact_forces[0:17, 2]
    sideways = contact_forces[:, 1]
    over = np.clip(dof_pos - dof_pos_limits[0:12, 1], 0.0, None)
    rows = np.stack([dof_pos[0:3], dof_pos[3:6]])
    cols = np.stack([dof_pos[0:3], dof_pos[3:6]], axis=-1)
    per_foot = np.linalg.norm(feet, axis=-1)
    per_axis = np.sum(feet, axis=0)
    joined = np.concatenate([base_lin_vel, dof_pos[0:2]])
    planar = np.stack([base_lin_vel[0], base_lin_vel[1]])
    contact = np.sum(per_foot > 1.0) + np.max(heights) - np.sum(over) - np.mean(sideways)
    shape = np.sum(rows * 2.0 - 1.0) - np.sum(cols[0:3, 1]) + np.mean(per_axis) + feet_z[0]
    return contact + 0.01 * shape - np.linalg.norm(joined) + np.sum(planar), {
        "contact": contact, "shape": shape}
