# Settings for the humanoid's gaits:  zoco solve walk -c examples/robots/humanoid_config.yaml
# A humanoid standing on its servo targets falls from a much smaller push than the Go2, so the
# search starts narrower: at N 256, K 50 the default spread (0.15) found nothing better than
# standing still (contact error 0.350), 0.05 walked with 0.135 and 0.02 with 0.117 (docs/robots.md).
robot: humanoid.yaml                      # relative to this file
optimizer: {init_std: 0.02, min_std: 0.005}
