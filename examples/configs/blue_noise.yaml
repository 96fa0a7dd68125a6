# The paper's CEM with blue noise over the knots: the same physics and cost, another search.
#   zoco solve trot -c examples/configs/blue_noise.yaml
# Each actuator's knot deviations are drawn as a 1/f^-1 series (noise_exponent -1; Table I: white,
# 0), so neighbouring knots tend to move apart. Measured (docs/optimizers.md): the best of -2..2 on
# seeds 0-2 (-0.5 ties it there and loses more of the trot on seeds 3-5); on the held-out seeds 3-5
# ahead of white noise on the pronk and the bound at every budget (12.8k-204.8k rollouts) and on the
# trot at 12.8k and 25.6k, tied on the trot at 51.2k and behind it at the paper's budget (0.0013
# against 0.0004); over seeds 0-5 behind on the trot at both (52 mismatched pairs against 38, 5
# against 2); on the gap at half its budget 1 of 3 seeds within its target (white: 3 of 3). So
# not the default.
preset: paper  # on the paper's Table I (white noise, implicitfast), as measured
optimizer:
  noise_exponent: -1.0
