"""rewardc from Python, end to end on quadcopter/hovering:

1. lint an LLM's answer before spending a training run on it,
2. compile the repaired reward and evaluate it on your own batched states,
3. change a weight without recompiling, and get the rewritten source,
4. roll out rewardc's simulator with that reward from Python.

Run from the repository root after building (docs/python.md):
    PYTHONPATH=build/python /usr/bin/python3 examples/python/quickstart.py
"""

import numpy as np

import rewardc

task = rewardc.Task("quadcopter/hovering")
print(f"{task.id}: {task.title}")
for o in task.observables:
    print(f"  {o.name:<16} {o.type:<5} {o.unit:<6} {o.meaning}")
for g in task.success:
    print(f"  success, {g.name}: {g.formula}")

# 1. An answer as an LLM might write it: prose around the code, one typo.
answer = '''Here is a reward for hovering:

```python
import numpy as np

def reward_function(copter_pos, target_pos, copter_angvels):
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 2.0 / (1.0 + distance)
    spin_penalty = 0.05 * np.sum(np.abs(copter_angvel))
    return distance_reward - spin_penalty
```
'''
print("\n--- rewardc.check on the answer")
for d in rewardc.check(answer, task, filename="answer.md"):
    print(d)

# 2. The repaired reward, compiled once, evaluated on a batch of states.
source = answer.replace("np.abs(copter_angvel))", "np.abs(copter_angvels))")
reward = rewardc.compile(source, task, filename="answer.md")
print(f"\n--- {reward}")
rng = np.random.default_rng(0)
n = 4096
states = {
    "copter_pos": rng.uniform(-2, 2, (n, 3)),
    "target_pos": np.tile([0.0, 0.0, 2.0], (n, 1)),
    "copter_angvels": rng.normal(0, 1, (n, 3)).astype(np.float32),  # float32 is fine too
}
rewards, components = reward(states)
print(f"rewards: shape {rewards.shape}, mean {rewards.mean():.4f}")
for name, values in components.items():
    print(f"  {name:<16} mean {values.mean():+.4f}")

# 3. Its tunable constants, and a new weight without recompiling.
for p in reward.params:
    print(f"  param {p.name:<22} {p.role:<9} {p.value:>6} at {p.at}")
spin = next(p for p in reward.params if p.value == 0.05)
reward.set_params({spin.at: 0.2})
print(f"mean reward with the spin weight at 0.2: {reward(states)[0].mean():.4f}")
print("the rewritten source:")
print(reward.source_with_params().split("```python")[1].split("```")[0].strip())

# 4. The simulator, stepped from Python with that reward (a gymnasium-style
#    vector env; finished episodes restart within the step).
env = rewardc.VecEnv(task, num_envs=256, seed=1, reward=reward)
obs, info = env.reset()
returns, ended = np.zeros(env.num_envs), 0
for step in range(300):
    actions = env.scripted_actions("scripted:hover")  # or your policy(obs)
    obs, r, terminated, truncated, info = env.step(actions)
    returns += r
    ended += int((terminated | truncated).sum())
distance = np.linalg.norm(info["observables"]["copter_pos"] - info["observables"]["target_pos"], axis=1)
print(f"\n--- {env}: 300 steps of the scripted hover controller")
print(f"mean return {returns.mean():.2f}, episodes ended {ended}, mean distance to target {distance.mean():.3f} m")
