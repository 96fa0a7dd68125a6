# The pronk's default before mirroring (pronk_25_knots.yaml) with momentum 0.65 instead of 0.6: a 5 ms step (400
# steps, the gaits' 2 s), 25 knots, momentum CEM from a spread of 0.2 with at least 26 elites, noise
# half as blue as the other gaits', under MuJoCo's Euler integrator. Not the default: on the Go2 it
# meets the paper's 0.02 at a quarter of the budget on seeds 3-5 where the default misses seed 5,
# but misses at an eighth on seed 4, and it is behind the default on Barkour v0 (docs/optimizers.md).
#   zoco solve pronk -c examples/configs/pronk_momentum_065.yaml --samples 512 --iterations 100
# Measured on the Go2 (docs/optimizers.md, seeds 3 / 4 / 5; the default in brackets): the pronk's
# mean contact error at 51.2k rollouts 0.0131 / 0.0138 / 0.0175 (0.0144 / 0.0169 / 0.0225), at
# 25.6k 0.0187 / 0.0213 / 0.0169 (0.0194 / 0.0187 / 0.0181), at 12.8k 0.0331 / 0.0413 / 0.0200
# (0.0319 / 0.0288 / 0.0300), at the paper's budget 0.0075 / 0.0088 / 0.0075 (0.0075 / 0.0081 /
# 0.0056). On Barkour v0 at 51.2k 0.0406 / 0.0219 / 0.0213 / 0.0238 on seeds 0 / 3 / 4 / 5 (0.0144 /
# 0.0187 / 0.0187 / 0.0194).
horizon: 400
knots: 25
mirror: false        # the default since the seventh session of 2026-12-24 mirrors (pronk_mirrored.yaml)
model:
  timestep: 0.005
  integrator: euler
optimizer:
  name: mcem
  init_std: 0.2
  momentum: 0.65
  noise_exponent: -0.5
  min_elites: 26
