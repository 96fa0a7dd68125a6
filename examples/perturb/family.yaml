# A family of plants up to issue30.yaml's sizes; each draw picks every range uniformly:
#   zoco replay DIR --perturb examples/perturb/family.yaml --draws 8 --seed 0
payload: [0, 0.2]
friction: {floor: [0.6, 1.0]}
pushes: [{time: [0.5, 1.5], impulse: [0, [-5, 5], 0]}]
