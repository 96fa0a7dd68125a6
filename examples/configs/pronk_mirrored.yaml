# The pronk's default since the seventh session of 2026-12-24 (zoco.tasks.gaits.PRONK_TUNED), named
# in full so that the file keeps its meaning if the default moves: pronk_25_knots.yaml (the default
# it replaced) over left-right mirrored controls (mirror; zoco/symmetry.py): each right leg's knots
# are its left twin's, so the search has half the knots. A 5 ms step (400 steps, the gaits' 2 s),
# 25 knots, momentum CEM from a spread of 0.2 with at least 26 elites, noise half as blue as the
# other gaits', under MuJoCo's Euler integrator.
#   zoco solve pronk -c examples/configs/pronk_mirrored.yaml    # = zoco solve pronk
# Measured on the Go2 (docs/optimizers.md, seeds 3 / 4 / 5; pronk_25_knots.yaml in brackets): the
# pronk's mean contact error at 51.2k rollouts 0.0112 / 0.0088 / 0.0063 (0.0144 / 0.0169 / 0.0225),
# at 25.6k 0.0088 / 0.0125 / 0.0088 (0.0194 / 0.0187 / 0.0181), at 12.8k 0.0138 / 0.0225 / 0.0088
# (0.0319 / 0.0288 / 0.0300), at the paper's budget 0.0088 / 0.0125 / 0.0100 (0.0075 / 0.0081 /
# 0.0056: there the unmirrored setting is the more accurate). On Barkour v0 at 51.2k 0.0094 /
# 0.0094 / 0.0094 / 0.0125 on seeds 0 / 3 / 4 / 5 (0.0144 / 0.0187 / 0.0187 / 0.0194).
horizon: 400
knots: 25
mirror: true
model:
  timestep: 0.005
  integrator: euler
optimizer:
  name: mcem
  init_std: 0.2
  momentum: 0.6
  noise_exponent: -0.5
  min_elites: 26
