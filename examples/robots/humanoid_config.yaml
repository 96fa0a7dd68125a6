# Settings for the humanoid's gaits:  zoco solve walk -c examples/robots/humanoid_config.yaml
# A humanoid standing on its servo targets falls from a much smaller push than the Go2, so the
# search starts narrower: at N 256, K 50 the default spread (0.15) found nothing better than
# standing still (contact error 0.350), 0.05 walked with 0.135 and 0.02 with 0.117 (docs/robots.md).
robot: humanoid.yaml                      # relative to this file
optimizer: {init_std: 0.02, min_std: 0.005}
# So narrow a search leaves the walk's last swing, cut off by the horizon, untaken (0.0475 on
# seeds 0-2 at the paper's budget); refining the last 4 knots at the default spread takes it
# (0.0075-0.0100 for 5,120 more rollouts, docs/robots.md).
refine: {free_knots: 4, iterations: 20}
