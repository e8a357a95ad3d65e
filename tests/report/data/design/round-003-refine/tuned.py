The feedback shows that the copter stays in the height band for the whole
episode but never reaches the target: the distance to it stays near 1.7 m and
the average velocities are close to zero. Hovering in place earns the height
bonus and avoids the speed penalty, which at 0.5 per m/s costs more than
flying closer gains from the distance term. Changes:

- a larger and steeper distance term, so that getting close pays clearly more;
- a bonus for every step the copter stays inside the height band, so that
  ending the episode early by crashing costs reward;
- a penalty on tilting (the body's z axis leaving the vertical), computed from
  the quaternion, because a tilted copter loses lift and falls;
- much smaller penalties on speed and spin, which were holding back the approach.

```python
import numpy as np

def reward_function(copter_pos, copter_rot, target_pos, copter_angvels, actions, copter_linvels):
    # closeness to the target, steeper near it
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 3.0 / (1.0 + 2.0 * distance)

    # staying airborne inside the band earns reward every step
    height = copter_pos[2]
    alive_bonus = 1.0 if 0.8 <= height <= 3.0 else 0.0

    # tilt: the body z axis leaving the vertical; its z component is
    # 1 - 2 (x^2 + y^2), so x^2 + y^2 is 0 when level and grows with tilt
    w, x, y, z = copter_rot[0], copter_rot[1], copter_rot[2], copter_rot[3]
    tilt_penalty = x * x + y * y

    # gentle damping
    speed_penalty = 0.02 * np.linalg.norm(copter_linvels)
    spin_penalty = 0.5 * np.sum(np.abs(copter_angvels))

    total = distance_reward + alive_bonus - tilt_penalty - speed_penalty - spin_penalty
    return total, {"distance": distance_reward, "alive": alive_bonus, "tilt": -tilt_penalty,
                   "speed": -speed_penalty, "spin": -spin_penalty}
```
