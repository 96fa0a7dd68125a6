# The pronk setting of pronk_fine_timestep.yaml (a 5 ms step, 30 knots, momentum CEM with a wider
# first search) with blue noise over the knots, under MuJoCo's default integrator, Euler, which
# integrates the servos' Kd explicitly (implicitfast, the paper preset's, implicitly); the paper names
# no integrator.
#   zoco solve pronk --samples 512 --iterations 100 -c examples/configs/pronk_euler.yaml
# Measured (docs/optimizers.md): at 51.2k rollouts the pronk's mean contact error is 0.0181 / 0.0213 /
# 0.0169 on seeds 3 / 4 / 5 (the paper's 0.02 met on two of three; without blue noise 0.0169 / 0.0106
# / 0.0381; pronk_fine_timestep.yaml 0.0444 / 0.0269 / 0.0256; Table I 0.0813 / 0.0675 / 0.0825),
# at 25.6k 0.0494-0.0694; at 12.8k the robot stays on the floor on seeds 3 and 5. A pronk setting,
# not a default: the bound loses with it (seed 3: 0.0319, Table I 0.0238; the trot 0.0075, 0.0088).
preset: paper  # on the paper's Table I (white noise, implicitfast), as measured
horizon: 400
knots: 30
model:
  timestep: 0.005
  integrator: euler
optimizer:
  name: mcem
  init_std: 0.3
  momentum: 0.6
  noise_exponent: -1
