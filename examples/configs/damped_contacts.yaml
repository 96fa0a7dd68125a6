# Damped contacts and a wider first search: off the paper's physics, so not a default.
#   zoco solve pronk -c examples/configs/damped_contacts.yaml
# A damping ratio of 3 on every robot-patch contact stops the feet's rebound after a landing
# (MuJoCo's default is 1). MuJoCo keeps the damping and takes a ninth of the stiffness: a softer
# floor, into which the standing Go2 sinks 5 mm. init_std 0.3 is the knots' first standard
# deviation (Table I: 0.15).
# Measured on the pronk and bound (docs/optimizers.md): lower contact error than Table I on
# every seed tried; on the trot, worse on two of three seeds.
preset: paper  # on the paper's Table I (white noise, implicitfast), as measured
model:
  contact_dampratio: 3.0
optimizer:
  init_std: 0.3
