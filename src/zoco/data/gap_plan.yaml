# Contact plan of the gap crossing (task `gap`, scene zoco.gap): T = 200 steps of 0.01 s.
#
# Made by zoco.gap.crossing_plan() with its defaults (tests/test_gap.py checks that they agree):
# the bound's timing (period 0.5 s, duty 0.6, front pair then rear pair, 0.2 s of initial stance),
# and for every stance the most advanced patch the foot can reach (0.18 m before or behind its hip)
# while the base accelerates from rest to 0.62 m/s in 0.5 s. The front pair steps onto the two walls
# at 0.7 s and 1.2 s and onto `goal` at 1.7 s; the rear pair steps on `start` at 0.45 s, on the walls
# at 0.95 s and 1.45 s, and lands on `goal` at 1.95 s. Left feet use wall_left, right feet wall_right,
# so each pair on the walls pushes on both. No foot ever touches `floor`.
horizon: 200
dt: 0.01
patches: [start, wall_left, wall_right, goal]
feet:
  FL:
  - {start: 0, stop: 50, patch: start}
  - {start: 50, stop: 70, contact: false}
  - {start: 70, stop: 100, patch: wall_left}
  - {start: 100, stop: 120, contact: false}
  - {start: 120, stop: 150, patch: wall_left}
  - {start: 150, stop: 170, contact: false}
  - {start: 170, stop: 200, patch: goal}
  FR:
  - {start: 0, stop: 50, patch: start}
  - {start: 50, stop: 70, contact: false}
  - {start: 70, stop: 100, patch: wall_right}
  - {start: 100, stop: 120, contact: false}
  - {start: 120, stop: 150, patch: wall_right}
  - {start: 150, stop: 170, contact: false}
  - {start: 170, stop: 200, patch: goal}
  RL:
  - {start: 0, stop: 25, patch: start}
  - {start: 25, stop: 45, contact: false}
  - {start: 45, stop: 75, patch: start}
  - {start: 75, stop: 95, contact: false}
  - {start: 95, stop: 125, patch: wall_left}
  - {start: 125, stop: 145, contact: false}
  - {start: 145, stop: 175, patch: wall_left}
  - {start: 175, stop: 195, contact: false}
  - {start: 195, stop: 200, patch: goal}
  RR:
  - {start: 0, stop: 25, patch: start}
  - {start: 25, stop: 45, contact: false}
  - {start: 45, stop: 75, patch: start}
  - {start: 75, stop: 95, contact: false}
  - {start: 95, stop: 125, patch: wall_right}
  - {start: 125, stop: 145, contact: false}
  - {start: 145, stop: 175, patch: wall_right}
  - {start: 175, stop: 195, contact: false}
  - {start: 195, stop: 200, patch: goal}
