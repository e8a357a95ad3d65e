Here is a first attempt:

```python
import numpy as np

def reward_function(copter_pos, target_pos):
    return -np.linalg.norm(copter_pos - target_pos)
```

And here is another one that also penalises spinning:

```python
import numpy as np

def reward_function(copter_pos, target_pos, copter_angvels):
    return -np.linalg.norm(copter_pos - target_pos) - 0.1 * np.sum(np.abs(copter_angvels))
```

Pick whichever works best.
# expect: error E0017 4:1
