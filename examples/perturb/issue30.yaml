# The perturbations of issue 30's targets, all at once:  zoco replay DIR --perturb examples/perturb/issue30.yaml
payload: 0.2                              # 20 % of the robot's mass on its base
friction: {floor: 0.6}                    # the floor's sliding friction 0.6x
pushes: [{time: 1.0, impulse: [0, 5, 0]}] # 5 N s lateral on the base at 1 s (mid-way through a 2-s gait)
