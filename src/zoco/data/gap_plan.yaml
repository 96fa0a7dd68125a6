# Contact plan of the gap crossing (task `gap`, scene zoco.scenes.gap): T = 200 steps of 0.01 s.
#
# Made by zoco.tasks.gap.crossing_plan() for the Go2 with its defaults (tests/test_gap.py checks
# that they agree): zoco.tasks.gap.CROSSING_GAIT's timing (a bound: period 0.45 s, duty 0.6, front
# pair then rear pair, 0.15 s of initial and 0.15 s of final stance), and for every stance the most
# advanced patch the foot can reach (0.18 m before or behind its hip) while the base accelerates
# from rest to 0.7 m/s in 0.5 s. The front pair steps onto the two walls at 0.61 s and 1.05 s and
# onto `goal` at 1.5 s (and again at 1.85 s); the rear pair steps on `start` at 0.38 s, on the
# walls at 0.83 s and 1.28 s, and lands on `goal` at 1.73 s, standing there for the last 0.27 s.
# Left feet use wall_left, right feet wall_right, so each pair on the walls pushes on both. No foot
# ever touches `floor`.
horizon: 200
dt: 0.01
patches: [start, wall_left, wall_right, goal]
feet:
  FL:
  - {start: 0, stop: 42, patch: start}
  - {start: 42, stop: 61, contact: false}
  - {start: 61, stop: 87, patch: wall_left}
  - {start: 87, stop: 105, contact: false}
  - {start: 105, stop: 132, patch: wall_left}
  - {start: 132, stop: 150, contact: false}
  - {start: 150, stop: 177, patch: goal}
  - {start: 177, stop: 185, contact: false}
  - {start: 185, stop: 200, patch: goal}
  FR:
  - {start: 0, stop: 42, patch: start}
  - {start: 42, stop: 61, contact: false}
  - {start: 61, stop: 87, patch: wall_right}
  - {start: 87, stop: 105, contact: false}
  - {start: 105, stop: 132, patch: wall_right}
  - {start: 132, stop: 150, contact: false}
  - {start: 150, stop: 177, patch: goal}
  - {start: 177, stop: 185, contact: false}
  - {start: 185, stop: 200, patch: goal}
  RL:
  - {start: 0, stop: 20, patch: start}
  - {start: 20, stop: 38, contact: false}
  - {start: 38, stop: 65, patch: start}
  - {start: 65, stop: 83, contact: false}
  - {start: 83, stop: 110, patch: wall_left}
  - {start: 110, stop: 128, contact: false}
  - {start: 128, stop: 155, patch: wall_left}
  - {start: 155, stop: 173, contact: false}
  - {start: 173, stop: 200, patch: goal}
  RR:
  - {start: 0, stop: 20, patch: start}
  - {start: 20, stop: 38, contact: false}
  - {start: 38, stop: 65, patch: start}
  - {start: 65, stop: 83, contact: false}
  - {start: 83, stop: 110, patch: wall_right}
  - {start: 110, stop: 128, contact: false}
  - {start: 128, stop: 155, patch: wall_right}
  - {start: 155, stop: 173, contact: false}
  - {start: 173, stop: 200, patch: goal}
