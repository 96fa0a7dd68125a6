# MuJoCo's humanoid (21 joints), from the MJCF model that mujoco-mjx ships (pip install -e ".[mjx]"):
#   zoco solve walk --robot examples/robots/humanoid.yaml
name: humanoid
description: MuJoCo's humanoid (mujoco-mjx's test model), 21 motors wrapped as PD servos
mjcf: package:mujoco.mjx/test_data/humanoid/humanoid.xml
end_effectors: {L: {body: foot_left}, R: {body: foot_right}}   # each foot's two capsules
home: no_efc                   # the keyframe of the straight pose (every joint at 0)
servo: {kp: 1000, kd: 20}       # stiff enough to balance: kp > m g h = 340 N m / rad at the ankles; the
                               # torque limits stay the motors' (gear x 1: 20 to 120 N m)
collision: feet_base           # the feet and the torso's two capsules
