# pre-commit install   (then ruff checks every commit; CI runs the same check in .ci/run)
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
