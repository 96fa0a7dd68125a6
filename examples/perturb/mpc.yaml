# Issue 30's closed-loop target plant:  zoco mpc trot --perturb examples/perturb/mpc.yaml
payload: 0.2                              # 20 % of the robot's mass on its base
friction: {floor: 0.6}                    # the floor's sliding friction 0.6x
pushes: [{time: 2.0, impulse: [0, 5, 0]}] # 5 N s lateral on the base at 2 s (of a 6-s run)
