# Velocity tracking (item 4 of issue 33; off Table II): the gaits cover about 90 % of v_des T, at a
# price in contact error.
#   zoco solve trot -c examples/configs/velocity_tracking.yaml
# Three changes to the cost, on top of the task's defaults: a running term toward the straight path
# p_0 + v_des t dt (position 100; the default 0), a weaker pull toward the nominal joints, which
# lets the legs stride (joints 1; Table II: 5), and dearer contacts, which buy back part of the
# accuracy the path term costs (w_C 30 a mismatched pair; Table II: 7.5). Measured on the Go2 at a
# quarter of the paper's budget, seeds 3-5 (docs/optimizers.md, "Velocity tracking"): 0.89-0.94 m
# of 1.0, at 1.6-4.8 times the defaults' contact error; at the paper's budget, seeds 3-5, 0.92-0.96 m
# at 0.0138 (each seed) / 0.0081-0.0175 / 0.0138-0.0187 (trot / pronk / bound; the defaults 0.0000 /
# 0.0081-0.0131 / 0.0050-0.0088), within the paper's 0.02 / 0.02 / 0.06. So not a default.
cost:
  position: 100.0
  joints: 1.0
  contact: 30.0
