"""Closed-loop runs (`zoco mpc`) side by side: per planner setting, the realized contact error, fall,
distance, planning time per replan (median, p95) and real-time factor, on the nominal plant and on
the perturbed one of examples/perturb/mpc.yaml (a 20 % payload, friction 0.6x, 5 N s lateral push at
2 s). Each run is saved as a result directory under --out; a markdown table is printed at the end.

    python benchmarks/mpc.py [--task trot] [--duration 6] [--settings N:K:H:S:R ...] [--threads 2]
        [--real-time] [--plants nominal perturbed] --out DIR
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from zoco import mpc
from zoco.mpc_config import mpc_settings
from zoco.outputs.results import write_result
from zoco.plant import read_perturb_file

PERTURBED = Path(__file__).resolve().parent.parent / "examples" / "perturb" / "mpc.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="trot")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--settings", nargs="+", default=["128:4:50:6:10"],
                        help="planner settings N:K:H:S:R (samples, iterations, horizon, knots, replan)")
    parser.add_argument("--plants", nargs="+", default=["nominal", "perturbed"], choices=["nominal", "perturbed"])
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--real-time", action="store_true")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    perturb = read_perturb_file(str(PERTURBED)).model_dump(mode="json")
    rows = []
    for setting in args.settings:
        n, k, h, s, r = (int(x) for x in setting.split(":"))
        for plant in args.plants:
            loop = {"horizon": h, "knots": s, "replan": r, "duration": args.duration, "real_time": args.real_time,
                    **({"perturb": perturb} if plant == "perturbed" else {})}
            solve = {"optimizer": {"samples": n, "iterations": k}, "seed": args.seed,
                     **({"threads": args.threads} if args.threads else {})}
            settings = mpc_settings(args.task, loop, solve)
            problem = mpc.executed_problem(settings)
            result = mpc.run(settings, problem, mpc.course_for_task(problem, h))
            out = args.out / f"{args.task}-{plant}-n{n}k{k}h{h}s{s}r{r}{'-rt' if args.real_time else ''}"
            m = write_result(result, out, force=True, extra={"mpc.yaml": settings.to_yaml()})
            rows.append((setting, plant, m))
            print(json.dumps({"setting": setting, "plant": plant, **{key: m[key] for key in (
                "realized_contact_error", "fell", "distance_m", "replan_ms", "real_time_factor")}}), flush=True)
    print(f"\n{args.task}, {args.duration:g} s, seed {args.seed}, {'real time' if args.real_time else 'synchronous'}"
          f", {platform.machine()} {platform.processor() or ''}\n")
    print("| N:K:H:S:R | plant | contact error | fell | distance (m) | replan ms median / p95 | real-time factor |")
    print("|---|---|---|---|---|---|---|")
    for setting, plant, m in rows:
        print(f"| {setting} | {plant} | {m['realized_contact_error']:.4f} | {'yes' if m['fell'] else 'no'} | "
              f"{m['distance_m']:.2f} | {m['replan_ms']['median']:.0f} / {m['replan_ms']['p95']:.0f} | "
              f"{m['real_time_factor']:.2f} |")


if __name__ == "__main__":
    main()
