# The pronk's default from the sixth to the seventh session of 2026-12-24, named in full so that the
# file keeps its meaning as the default moved (the default since, pronk_mirrored.yaml, is this with
# mirrored controls): pronk_half_blue.yaml (the default it replaced) with 25 knots instead of 30 and
# at least 26 elites (min_elites; 5 % of N from N 521, a fifth below N 126): a 5 ms step (400
# steps, the gaits' 2 s), momentum CEM from a spread of 0.2, noise half as blue as the other
# gaits', under MuJoCo's Euler integrator.
#   zoco solve pronk -c examples/configs/pronk_25_knots.yaml
# Each rollout simulates twice the steps of a 10 ms one.
# Measured on the Go2 (docs/optimizers.md, seeds 3 / 4 / 5; pronk_half_blue.yaml in brackets): the
# pronk's mean contact error at the paper's budget 0.0075 / 0.0081 / 0.0056 (0.0081 / 0.0094 /
# 0.0131; seeds 0-2 0.0075 / 0.0075 / 0.0088), at 51.2k rollouts 0.0144 / 0.0169 /
# 0.0225 (0.0156 / 0.0200 / 0.0175: the paper's 0.02 missed on seed 5, met there before), at 25.6k
# 0.0194 / 0.0187 / 0.0181, the 0.02 met on each (0.0338 / 0.0312 / 0.0369), at 12.8k 0.0319 /
# 0.0288 / 0.0300 (0.0963 / 0.1075 / 0.1300). On Barkour v0 at 51.2k 0.0144 / 0.0187 / 0.0187 /
# 0.0194 on seeds 0 / 3 / 4 / 5 (0.0488 / 0.0369 / 0.0300 / 0.0544; docs/robots.md).
horizon: 400
knots: 25
mirror: false        # the default since the seventh session of 2026-12-24 mirrors (pronk_mirrored.yaml)
model:
  timestep: 0.005
  integrator: euler
optimizer:
  name: mcem
  init_std: 0.2
  momentum: 0.6
  noise_exponent: -0.5
  min_elites: 26
