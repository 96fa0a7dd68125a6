"""The optimizers side by side: best mean contact error and cost per gait at several budgets (N x K rollouts).

Each (optimizer variant, gait, seed, budget) is one solve at the task's defaults with that variant's
optimizer settings and the budget's N and K (12.8k: N 128 x K 100, 25.6k: 256 x 100, 51.2k: 512 x
100, a quarter of the paper's, as `zoco solve GAIT --samples 512 --iterations 100`; 204.8k: 1024 x
200, the paper's). Records are appended to --json as they finish (a rerun with the same file skips
what is there, so a long comparison can be stopped and resumed); then a markdown table (mean and
worst over the seeds, per budget) and a figure (contact error against rollouts, one line per
variant, one panel per gait) are written beside it.

    python benchmarks/optimizers.py [--variants cem mcem mppi cmaes] [--variants-file FILE]
        [--gaits trot pronk bound] [--seeds 3 4 5] [--budgets 12800 51200 204800] [--json FILE]

--variants-file is YAML, a label per variant and its ``optimizer:`` section (without samples and
iterations), e.g. ``{cem-keep: {name: cem, keep_elites: 0.2}}``, or its config sections by name when
a variant changes more than the optimizer, e.g. ``{damped: {preset: paper, optimizer: {init_std: 0.3},
model: {contact_dampratio: 3.0}}}``; the built-in labels are VARIANTS. Each applies to the task's
defaults (the gait tasks' blue noise under Euler; the pronk's own setting), unless it has
``preset: paper`` (Table I's white noise under implicitfast), as every built-in variant but ``default`` has.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
from pathlib import Path

import mujoco
import yaml

import zoco
from zoco import solver
from zoco.files import replacing
from zoco.metrics import summarize
from zoco.rollout.base import default_threads

EXAMPLES = Path(__file__).parents[1] / "examples" / "configs"
BUDGETS = {12800: (128, 100), 25600: (256, 100), 51200: (512, 100), 204800: (1024, 200)}
"""Rollouts -> (N, K)."""
PAPER_PHYSICS = {"preset": "paper"}
"""Table I's white noise under implicitfast, where the gait tasks' defaults have blue noise under Euler."""
VARIANTS = {
    "default": {},  # each task's own defaults (the pronk's: mcem on 5 ms steps)
    "cem": {**PAPER_PHYSICS, "optimizer": {"name": "cem"}},  # the paper's Table I
    "mcem": {**PAPER_PHYSICS, "optimizer": {"name": "mcem", "momentum": 0.6}},
    "mppi": {**PAPER_PHYSICS, "optimizer": {"name": "mppi", "adaptive_ess": 0.02, "std_decay": 0.98, "min_std": 0.02}},
    "cmaes": {**PAPER_PHYSICS, "optimizer": {"name": "cmaes"}},
    # 20 % parents: the best of 0.05-0.5 on seeds 0-2
    "cmaes-elite": {**PAPER_PHYSICS, "optimizer": {"name": "cmaes", "elite_fraction": 0.2}},
    # the same 26 parents at every N (0.2's at N 128)
    "cmaes-26": {**PAPER_PHYSICS, "optimizer": {"name": "cmaes", "parents": 26}},
    # The paper's CEM with blue noise over the knots (noise_exponent -1, the best of -2..2 on seeds 0-2).
    "cem-blue": yaml.safe_load((EXAMPLES / "blue_noise.yaml").read_text()),
    # Not an optimizer: the paper's CEM on damped contacts (off the paper's physics; docs/optimizers.md).
    "cem-damped": yaml.safe_load((EXAMPLES / "damped_contacts.yaml").read_text()),
}
"""From the tuning runs on seeds 0-2 at 12.8k (docs/optimizers.md has what was tried); reported on seeds
3-5. All but `default` on the paper's physics, as they were measured."""
PAPER = {"trot": 0.02, "pronk": 0.02, "bound": 0.06}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variants", nargs="+", default=None, help="labels to run [default: all known]")
    parser.add_argument("--variants-file", type=Path, help="YAML: label -> optimizer section, or config sections")
    parser.add_argument("--gaits", nargs="+", default=list(PAPER))
    parser.add_argument("--seeds", type=int, nargs="+", default=[3, 4, 5])
    parser.add_argument("--budgets", type=int, nargs="+", default=[12800, 51200, 204800], choices=sorted(BUDGETS))
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--json", type=Path, default=Path("runs/optimizers/records.json"))
    args = parser.parse_args(argv)
    variants = dict(VARIANTS) | (yaml.safe_load(args.variants_file.read_text()) if args.variants_file else {})
    labels = args.variants or list(variants)
    records = json.loads(args.json.read_text()) if args.json.exists() else []
    done = {(r["optimizer"], r["gait"], r["seed"], r["rollouts"]) for r in records}
    for budget in args.budgets:
        for gait in args.gaits:
            for label in labels:
                for seed in args.seeds:
                    if (label, gait, seed, budget) not in done:
                        records.append(run(label, variants[label], gait, seed, budget, args.threads))
                        save(args.json, records)
    chosen = [r for r in records if r["optimizer"] in labels and r["gait"] in args.gaits and r["seed"] in args.seeds
              and r["rollouts"] in args.budgets]
    machine = f"{platform.machine()}, {args.threads} rollout threads, MuJoCo {mujoco.__version__}"
    text = table(chosen, labels, args.gaits, args.budgets, f"seeds {', '.join(map(str, args.seeds))}; {machine}")
    print(text)
    args.json.with_suffix(".md").write_text(text + "\n")
    figure(chosen, labels, args.gaits, args.json.with_suffix(".png"))


def sections(variant: dict) -> dict:
    """A variant's config sections: an optimizer section alone is the ``optimizer`` one."""
    return variant if "optimizer" in variant else {"optimizer": variant}


def config_of(variant: dict, gait: str, seed: int, budget: int, threads: int) -> zoco.SolveConfig:
    """The solve of one record: the gait task's defaults, the variant's changes, the budget's N and K."""
    samples, iterations = BUDGETS[budget]
    changes = sections(variant)
    return zoco.get_task(gait).default_config().updated(
        {**changes, "optimizer": {**changes["optimizer"], "samples": samples, "iterations": iterations},
         "seed": seed, "threads": threads})


def run(label: str, variant: dict, gait: str, seed: int, budget: int, threads: int) -> dict:
    config = config_of(variant, gait, seed, budget, threads)
    samples, iterations = config.optimizer.samples, config.optimizer.iterations
    changes = sections(variant)
    optimizer = changes["optimizer"]
    summary = summarize(solver.run(zoco.build_problem(config)))
    others = {name: section for name, section in changes.items() if name != "optimizer"}
    record = {"optimizer": label, "settings": optimizer, **({"other_settings": others} if others else {}),
              "gait": gait, "seed": seed, "rollouts": budget,
              "samples": samples, "iterations": iterations, "mean_contact_error": summary["mean_contact_error"],
              "contact_error_kinds": summary["contact_error_kinds"], "distance_m": summary["distance_m"],
              "cost": summary["final_cost"], "wall_time_s": summary["wall_time_s"]}
    print(f"{label:8s} {gait:6s} seed {seed} {budget:>6d} rollouts: contact error {record['mean_contact_error']:.4f} "
          f"cost {record['cost']:.1f} ({record['wall_time_s']:.0f} s)", flush=True)
    return record


def save(path: Path, records: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as temporary:
        temporary.write_text(json.dumps(records, indent=1))


def table(records: list[dict], labels: list[str], gaits: list[str], budgets: list[int], title: str) -> str:
    head = " | ".join(f"{b / 1000:g}k rollouts" for b in budgets)
    lines = [f"Best trajectory's mean contact error, mean (worst) over the seeds, and mean cost; {title}", "",
             f"| gait | optimizer | {head} | mean cost at {budgets[-1] / 1000:g}k |",
             "|---|---|" + "---|" * (len(budgets) + 1)]
    for gait in gaits:
        for label in labels:
            cells = []
            for budget in budgets:
                runs = [r for r in records if (r["optimizer"], r["gait"], r["rollouts"]) == (label, gait, budget)]
                errors = [r["mean_contact_error"] for r in runs]
                cells.append(f"{statistics.mean(errors):.4f} ({max(errors):.4f})" if errors else "")
            # the cost column is the last budget's alone: blank where that budget was not run
            last = [r["cost"] for r in runs]
            cost = f"{statistics.mean(last):.1f}" if last else ""
            lines.append(f"| {gait} (paper {PAPER.get(gait, '-')}) | {label} | {' | '.join(cells)} | {cost} |")
    return "\n".join(lines)


def figure(records: list[dict], labels: list[str], gaits: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(gaits), figsize=(4.2 * len(gaits), 3.4), sharey=True, squeeze=False)
    for ax, gait in zip(axes[0], gaits):
        for label in labels:
            runs = [r for r in records if (r["optimizer"], r["gait"]) == (label, gait)]
            budgets = sorted({r["rollouts"] for r in runs})
            means = [statistics.mean(r["mean_contact_error"] for r in runs if r["rollouts"] == b) for b in budgets]
            line, = ax.plot(budgets, means, marker="o", label=label)
            ax.scatter([r["rollouts"] for r in runs], [r["mean_contact_error"] for r in runs], s=8,
                       color=line.get_color(), alpha=0.5)
        if gait in PAPER:
            ax.axhline(PAPER[gait], color="grey", linestyle=":", label="paper (CEM, 204.8k)")
        ax.set(title=gait, xscale="log", xlabel="rollouts (N x K)")
        shown = sorted({r["rollouts"] for r in records if r["gait"] == gait})
        ax.set_xticks(shown, [f"{b / 1000:g}k" for b in shown])  # the budgets, not log-scale decades
        ax.minorticks_off()
    axes[0][0].set_ylabel("mean contact error")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
