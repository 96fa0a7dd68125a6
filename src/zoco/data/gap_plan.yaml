# Contact plan of the gap crossing (task `gap`, scene zoco.gap): T = 200 steps of 0.01 s.
#
# Timing is the trot task's (period 0.5 s, duty 0.6, diagonal pairs FL+RR and FR+RL, 0.2 s of
# initial stance), so every step is one the optimizer already realizes on flat ground; each
# stance's patch is the one under that foot's mid-stance foothold when the base moves from
# x = -0.245 m to x = 1.05 m (every foot ends on `goal`, which needs ~0.3 m more than v_des T dt).
# Planned footholds stay >= 0.07 m from the platform edges. Left feet use wall_left and right
# feet wall_right, so a diagonal pair on the walls pushes on both of them. The last FR+RL step
# lands at 1.9 s, leaving 0.1 s with all four feet on `goal`. No foot ever touches `floor`.
horizon: 200
dt: 0.01
patches: [start, wall_left, wall_right, goal]
feet:
  FL:
    - {start: 0, stop: 50, patch: start}
    - {start: 50, stop: 70, contact: false}
    - {start: 70, stop: 100, patch: wall_left}
    - {start: 100, stop: 120, contact: false}
    - {start: 120, stop: 150, patch: goal}
    - {start: 150, stop: 170, contact: false}
    - {start: 170, stop: 200, patch: goal}
  FR:
    - {start: 0, stop: 25, patch: start}
    - {start: 25, stop: 45, contact: false}
    - {start: 45, stop: 75, patch: wall_right}
    - {start: 75, stop: 95, contact: false}
    - {start: 95, stop: 125, patch: wall_right}
    - {start: 125, stop: 145, contact: false}
    - {start: 145, stop: 175, patch: goal}
    - {start: 175, stop: 190, contact: false}
    - {start: 190, stop: 200, patch: goal}
  RL:
    - {start: 0, stop: 25, patch: start}
    - {start: 25, stop: 45, contact: false}
    - {start: 45, stop: 75, patch: start}
    - {start: 75, stop: 95, contact: false}
    - {start: 95, stop: 125, patch: wall_left}
    - {start: 125, stop: 145, contact: false}
    - {start: 145, stop: 175, patch: wall_left}
    - {start: 175, stop: 190, contact: false}
    - {start: 190, stop: 200, patch: goal}
  RR:
    - {start: 0, stop: 50, patch: start}
    - {start: 50, stop: 70, contact: false}
    - {start: 70, stop: 100, patch: wall_right}
    - {start: 100, stop: 120, contact: false}
    - {start: 120, stop: 150, patch: wall_right}
    - {start: 150, stop: 170, contact: false}
    - {start: 170, stop: 200, patch: goal}
