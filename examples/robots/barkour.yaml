# Google's Barkour v0 quadruped, from the MJCF model that mujoco-mjx ships (pip install -e ".[mjx]"):
#   zoco solve trot --robot examples/robots/barkour.yaml
name: barkour
description: Google's Barkour v0 quadruped (mujoco-mjx's test model), 12 position servos, kp 35
mjcf: package:mujoco.mjx/test_data/barkour_v0/assets/barkour_v0_mjx.xml
end_effectors:                 # the lower legs, whose only colliding geoms are the foot spheres
  FL: lower_leg_1to1_front_left
  FR: lower_leg_1to1_front_right
  RL: lower_leg_1to1_hind_left
  RR: lower_leg_1to1_hind_right
home: standing                 # the model's keyframe
collision: feet_base           # the feet (the chassis has no collision geom)
