# Isaac Gym's quaternion helpers (torch_utils) on one env's quaternion in the
# task's order (x, y, z, w here); unsqueeze / squeeze / detach / clone as
# torch computes them per environment; a task constant gets its batch axis;
# a clip with one bound left open (None). The helpers may be imported from
# their modules, or called without an import as Eureka's outputs do.
# task: examples/isaacgym/quadcopter.toml
import torch
from isaacgym.torch_utils import quat_rotate_inverse as to_body
from isaacgymenvs.utils.torch_jit_utils import *


@torch.jit.script
def compute_quadcopter_reward(root_positions, root_quats, root_linvels, root_angvels):
    ups = quat_axis(root_quats, 2)
    up_reward = 1.0 / (1.0 + torch.abs(1 - ups[..., 2]) ** 2)
    local_vel = to_body(root_quats, root_linvels)
    heading = quat_rotate(root_quats, torch.tensor([1.0, 0.0, 0.0]))
    level = quat_mul(root_quats, quat_conjugate(root_quats))
    roll, pitch, yaw = get_euler_xyz(root_quats)
    direction = normalize(root_positions)
    clamped = tensor_clamp(root_angvels, -torch.ones_like(root_angvels), torch.ones_like(root_angvels))
    speed = torch.clip(torch.norm(root_linvels, dim=-1).detach().clone(), 0.0, None)
    weights = torch.tensor([0.5, 0.25, 0.25]).unsqueeze(0)
    scaled = (speed.unsqueeze(-1) * direction * weights).sum(dim=-1)
    squeezed = torch.sum(clamped, dim=-1, keepdim=True).squeeze(-1)
    tilt = quat_diff_rad(root_quats, level)
    return (up_reward - 0.1 * local_vel[..., 0] ** 2 + heading[..., 2] + torch.cos(roll) * torch.cos(pitch)
            + 0.01 * yaw + scaled + 0.1 * squeezed - 0.1 * tilt)
