# A small batch: 3 gaits x 2 speeds x 2 seeds = 12 short jobs (about a minute on 2 cores).
#   zoco batch examples/batch/small.yaml --out runs/small.h5
#   zoco dataset info runs/small.h5
name: small
task: trot
base:                      # shorter and cheaper than the task defaults, as in a config file
  horizon: 100
  knots: 10
  optimizer: {samples: 64, iterations: 8}
grid:                      # every combination is one job
  gait: [trot, pronk, bound]
  v_des: [0.3, 0.5]        # forward speed; [vx, vy, wz] for a full vector
  seed: {range: 2}
