# task: quadcopter/hovering
To make the quadcopter hover, reward it for staying close to the target.

The reward should fall off with the distance between `copter_pos` and
`target_pos`, and penalise large angular velocities.

I hope this helps!
# expect: error E0016 1:1
