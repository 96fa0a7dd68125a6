# A 5 ms simulation step (Table I: 10 ms): the paper's physics, optimizer and cost, a finer integration.
#   zoco solve bound -c examples/configs/fine_timestep.yaml
# The step is also the plan's and the cost's: the horizon counts steps, so 400 keeps the gaits' 2 s,
# and each rollout simulates twice the steps (about twice the wall time). At 10 ms MuJoCo's contact
# time constant sits at its floor of two steps and a landing foot rebounds; at 5 ms it rebounds half
# as often at the floor's own stiffness (tests/test_contacts.py).
# Measured (docs/optimizers.md): at 51.2k rollouts lower contact error than Table I's 10 ms on every
# gait and seed 3-5 (the trot's 0.01 and the bound's 0.03 met, the pronk's 0.02 not), and at the
# paper's budget on the pronk and the bound (0.0387-0.0400, 0.0006-0.0031); behind it on the trot at
# 12.8k and at the paper's budget on seeds 3-4 (0.0006 against 0.0000). So not the default.
preset: paper  # on the paper's Table I (white noise, implicitfast), as measured
horizon: 400
model:
  timestep: 0.005
