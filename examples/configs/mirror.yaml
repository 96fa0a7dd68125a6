# The task's defaults over left-right mirrored controls (zoco/symmetry.py): each right leg's knots
# are its left twin's, so the search has half the knots. For plans whose feet move in mirrored pairs
# (the pronk, whose default this is already, the bound, the humanoid's hop).
#   zoco solve bound -c examples/configs/mirror.yaml --samples 512 --iterations 100
# Measured on the Go2's bound, seeds 3 / 4 / 5 (docs/optimizers.md; the default in brackets): at
# 51.2k rollouts 0.0075 / 0.0075 / 0.0050 (0.0238 / 0.0262 / 0.0163), at 25.6k 0.0150 / 0.0150 /
# 0.0225 (0.0275 / 0.0288 / 0.0200), at 12.8k 0.0125 / 0.0250 / 0.0200 (0.0375 / 0.0400 / 0.0488);
# at the paper's budget not measured.
mirror: true
