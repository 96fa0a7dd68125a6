# The paper's CEM with blue noise over the knots: the same physics and cost, another search.
#   zoco solve trot -c examples/configs/blue_noise.yaml
# Each actuator's knot deviations are drawn as a 1/f^-1 series (noise_exponent -1; Table I: white,
# 0), so neighbouring knots tend to move apart. Measured (docs/optimizers.md): the best of -2..2 on
# seeds 0-2, and on the held-out seeds 3-5 ahead of white noise on every gait at 12.8k, 25.6k and
# 51.2k rollouts but the trot at 51.2k, a tie.
optimizer:
  noise_exponent: -1.0
