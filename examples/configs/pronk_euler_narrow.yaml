# The pronk's default earlier on 2026-12-24 (then pronk_half_blue.yaml: the same with
# noise_exponent -0.5; now that with a floor of 26 elites), named in full so that the file keeps its
# meaning as the default moved: pronk_euler.yaml's setting with a narrower first search (init_std
# 0.2 instead of 0.3), a 5 ms step (400 steps, the gaits' 2 s), 30 knots, momentum CEM, blue noise
# over the knots under MuJoCo's Euler integrator.
#   zoco solve pronk -c examples/configs/pronk_euler_narrow.yaml
# Each rollout simulates twice the steps of a 10 ms one.
# Measured (docs/optimizers.md, seeds 3 / 4 / 5): at the paper's budget the pronk's mean contact error
# is 0.0112 / 0.0112 / 0.0106 (the paper: 0.02; the earlier default 0.0500 / 0.0475 / 0.0500), at 51.2k
# rollouts 0.0225 / 0.0275 / 0.0238 (0.0550 / 0.0612 / 0.0600; pronk_euler.yaml 0.0181 / 0.0213 /
# 0.0169), at 25.6k 0.0344 / 0.0519 / 0.0325 (0.0838 / 0.0638 / 0.0650). At 12.8k behind the earlier
# default on seeds 3 and 4 (0.0894 / 0.1569 / 0.0838 against 0.0862 / 0.1200 / 0.1075).
horizon: 400
knots: 30
mirror: false        # the default since the seventh session of 2026-12-24 mirrors (pronk_mirrored.yaml)
model:
  timestep: 0.005
  integrator: euler
optimizer:
  name: mcem
  init_std: 0.2
  momentum: 0.6
  noise_exponent: -1
  min_elites: 1
