# The pronk's default in a later session of 2026-12-24, named in full so that the file keeps its
# meaning as the default moved: pronk_euler_narrow.yaml (the default it replaced) with the knots'
# noise half as blue (noise_exponent -0.5 instead of -1): a 5 ms step (400 steps, the gaits' 2 s),
# 30 knots, momentum CEM from a spread of 0.2, under MuJoCo's Euler integrator, no floor on the
# elites. The default since (pronk_25_knots.yaml) runs 25 knots and at least 26 elites.
#   zoco solve pronk -c examples/configs/pronk_half_blue.yaml
# Each rollout simulates twice the steps of a 10 ms one.
# Measured on the Go2 (docs/optimizers.md, seeds 3 / 4 / 5): the pronk's mean contact error at the
# paper's budget 0.0081 / 0.0094 / 0.0131 (pronk_euler_narrow.yaml 0.0112 / 0.0112 / 0.0106), at
# 51.2k rollouts 0.0156 / 0.0200 / 0.0175, the paper's 0.02 met on each (0.0225 / 0.0275 / 0.0238),
# at 25.6k 0.0338 / 0.0312 / 0.0369 (0.0344 / 0.0519 / 0.0325), at 12.8k a little behind it (0.0963 /
# 0.1075 / 0.1300 against 0.0894 / 0.1569 / 0.0838). On Barkour v0
# behind it on each seed measured: 0.0300-0.0544 against 0.0231-0.0294 at 51.2k (docs/robots.md).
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
  noise_exponent: -0.5
  min_elites: 1
