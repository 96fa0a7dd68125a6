# The pronk's best measured setting on the paper's physics: a 5 ms step (400 steps, the gaits' 2 s),
# 30 knots, momentum CEM with a wider first search.
#   zoco solve pronk -c examples/configs/pronk_fine_timestep.yaml
# Each rollout simulates twice the steps of Table I's 10 ms (about twice the wall time a rollout).
# Measured (docs/optimizers.md): at the paper's budget the pronk's mean contact error is 0.0138-0.0194
# on each of seeds 0-5 (the paper: 0.02; Table I at 10 ms 0.0575-0.0638 on seeds 3-5, the 5 ms step
# with Table I's optimizer 0.0387-0.0400), on the paper's physics and cost. Ahead of both at 25.6k and
# 51.2k rollouts, behind at 12.8k; on the trot and the bound behind the 5 ms step with Table I's
# optimizer at 51.2k. So a pronk setting, not a default.
preset: paper  # on the paper's Table I (white noise, implicitfast), as measured
horizon: 400
knots: 30
model:
  timestep: 0.005
optimizer:
  name: mcem
  init_std: 0.3
  momentum: 0.6
