# Isaac Gym's `return reward, reset`: the reward is taken, the termination
# flag is reported and not used; task constants are read as parameters and
# `device=x.device` is accepted (where a tensor lives does not change it).
# task: examples/isaacgym/quadcopter.toml
import torch


@torch.jit.script
def compute_quadcopter_reward(root_positions, actions, reset_buf, progress_buf,
                              max_episode_length: int, dt: float):
    target = torch.tensor([0.0, 0.0, 1.0], device=root_positions.device)
    distance = torch.norm(root_positions - target, dim=-1)
    reward = 1.0 / (1.0 + distance * distance) - dt * torch.sum(actions ** 2, dim=-1)
    ones = torch.ones_like(reset_buf)
    reset = torch.where(progress_buf >= max_episode_length - 1, ones, reset_buf)
    # expect: warning W0104 17:20
    return reward, reset
