# A decorator that may change what the function computes is rejected; the
# ones that leave it as written are accepted.
# task: quadcopter/hovering
import torch


@torch.jit.script
def helper(d):
    return 1.0 / (1.0 + d)


@functools.lru_cache(maxsize=None)
# expect: error E0307 12:1
@torch.no_grad()
def reward_function(copter_pos, target_pos):
    return helper(torch.norm(copter_pos - target_pos, dim=-1))
