"""A corpus of bad inputs across zoco's commands and files, each with the error it must give.

Every case is a command line (``{tmp}`` is the case's own folder, ``{result}`` a small solved result
copied into it) and the files written there first; the expected text is the message's essential
part. `tests/test_bad_inputs.py` runs them all; ``python tests/bad_inputs.py`` prints how many end
in a clean error (exit status 2, one ``error:`` line, no traceback) and how many of those give the
expected message; a case that hangs for 60 s counts as not clean.
"""

from __future__ import annotations

from dataclasses import dataclass, field

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n" \
       "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n" \
       "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]\n" \
       "g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]\nh: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]\n"
"""A YAML "billion laughs": 9^8 = 43 million strings once its aliases are expanded."""

PLAN = "horizon: 200\ndt: 0.01\npatches: [floor]\nfeet:\n" + "".join(
    f"  {foot}: [{{start: 0, stop: 200, patch: floor}}]\n" for foot in ("FL", "FR", "RL", "RR"))
SOLVE = ["solve", "trot", "-n", "4", "-k", "1", "--threads", "1", "--quiet"]
H5_WITHOUT_JOBS = "@h5: a file with zoco's dataset tag and nothing in it"


@dataclass(frozen=True)
class Case:
    name: str
    argv: list[str]
    expected: str
    files: dict[str, str] = field(default_factory=dict)
    needs_result: bool = False


CASES = [
    # ---- config files
    Case("config nan weight", [*SOLVE, "-c", "{tmp}/c.yaml"], "cost.height: Input should be a finite number",
         {"c.yaml": "cost: {height: .nan}\n"}),
    Case("config inf v_des", [*SOLVE, "-c", "{tmp}/c.yaml"], "v_des.0: Input should be a finite number",
         {"c.yaml": "v_des: [.inf, 0, 0]\n"}),
    Case("config mirror on the trot", [*SOLVE, "-c", "{tmp}/c.yaml"], "mirror: the contact plan is not left-right "
         "symmetric: 'FL' is in contact at step 25 and its mirror twin 'FR' is not", {"c.yaml": "mirror: true\n"}),
    Case("config mirror not a bool", [*SOLVE, "-c", "{tmp}/c.yaml"], "mirror: Input should be a valid boolean",
         {"c.yaml": "mirror: sideways\n"}),
    Case("config inf init_std", [*SOLVE, "-c", "{tmp}/c.yaml"], "cem.init_std: Input should be a finite number",
         {"c.yaml": "cem: {init_std: .inf}\n"}),
    Case("config not a mapping", [*SOLVE, "-c", "{tmp}/c.yaml"], "expected a mapping of config fields",
         {"c.yaml": "- 1\n- 2\n"}),
    Case("config bad yaml", [*SOLVE, "-c", "{tmp}/c.yaml"], "not valid YAML", {"c.yaml": "cost: {height: [\n"}),
    Case("config alias bomb", [*SOLVE, "-c", "{tmp}/c.yaml"], "too many YAML aliases", {"c.yaml": BOMB}),
    Case("config unknown field", [*SOLVE, "-c", "{tmp}/c.yaml"], "seeds: Extra inputs are not permitted",
         {"c.yaml": "seeds: 3\n"}),
    Case("config wrong type", [*SOLVE, "-c", "{tmp}/c.yaml"], "horizon: Input should be a valid integer",
         {"c.yaml": "horizon: abc\n"}),
    Case("config one knot", [*SOLVE, "-c", "{tmp}/c.yaml"], "knots: Input should be greater than or equal to 2",
         {"c.yaml": "knots: 1\n"}),
    Case("config zero timestep", [*SOLVE, "-c", "{tmp}/c.yaml"], "model.timestep: Input should be greater than 0",
         {"c.yaml": "model: {timestep: 0}\n"}),
    Case("config negative contact damping", [*SOLVE, "-c", "{tmp}/c.yaml"],
         "model.contact_dampratio: Input should be greater than 0", {"c.yaml": "model: {contact_dampratio: -1}\n"}),
    Case("config noise exponent out of range", [*SOLVE, "-c", "{tmp}/c.yaml"],
         "optimizer.noise_exponent: Input should be greater than or equal to -8",
         {"c.yaml": "optimizer: {noise_exponent: -9}\n"}),
    Case("config colored noise for cmaes", [*SOLVE, "-c", "{tmp}/c.yaml"],
         "optimizer.noise_exponent: Extra inputs are not permitted",
         {"c.yaml": "optimizer: {name: cmaes, noise_exponent: 2}\n"}),
    Case("config other task", [*SOLVE, "-c", "{tmp}/c.yaml"], "is a config for task 'gap', not 'trot'",
         {"c.yaml": "task: gap\n"}),
    Case("config missing file", [*SOLVE, "-c", "{tmp}/none.yaml"], "cannot read config file"),
    Case("config is a folder", [*SOLVE, "-c", "{tmp}"], "cannot read config file"),
    Case("gap nan scene", ["solve", "gap", "-n", "4", "-k", "1", "--quiet", "-c", "{tmp}/c.yaml"],
         "scene_params.gap_length: Input should be a finite number", {"c.yaml": "scene_params: {gap_length: .nan}\n"}),
    Case("huge samples", ["solve", "trot", "-n", "2000000000", "-k", "1", "--quiet"], "would need about"),
    Case("huge refinement", ["solve", "gap", "-n", "4", "-k", "1", "--refine-samples", "900000000", "--quiet"],
         "would need about"),
    Case("huge horizon", [*SOLVE, "-c", "{tmp}/c.yaml"], "horizon: Input should be less than or equal to 100000",
         {"c.yaml": "horizon: 100000000000\nknots: 4\n"}),
    # ---- command-line options
    Case("negative seed", [*SOLVE, "--seed", "-1"], "seed: Input should be greater than or equal to 0"),
    Case("zero threads", ["solve", "trot", "-n", "4", "-k", "1", "--threads", "0", "--quiet"],
         "threads: Input should be greater than or equal to 1"),
    Case("one sample", ["solve", "trot", "-n", "1", "-k", "1", "--quiet"],
         "samples: Input should be greater than or equal to 2"),
    Case("unknown backend", [*SOLVE, "--backend", "gpu"], "unknown backend 'gpu'"),
    Case("unknown task", ["solve", "gallop", "--quiet"], "unknown task 'gallop'"),
    Case("unknown optimizer", [*SOLVE, "--optimizer", "anneal"], "unknown optimizer 'anneal'"),
    Case("unknown robot", [*SOLVE, "--robot", "spot"], "unknown robot 'spot'"),
    Case("contact implicit gait", [*SOLVE, "--contact-implicit"], "has no contact-implicit variant"),
    # ---- plan files
    Case("plan nan dt", [*SOLVE, "--plan", "{tmp}/p.yaml"], "dt must be a positive finite number",
         {"p.yaml": PLAN.replace("dt: 0.01", "dt: .nan")}),
    Case("plan inf dt", [*SOLVE, "--plan", "{tmp}/p.yaml"], "dt must be a positive finite number",
         {"p.yaml": PLAN.replace("dt: 0.01", "dt: .inf")}),
    Case("plan patches not a list", [*SOLVE, "--plan", "{tmp}/p.yaml"], "patches must be a list of patch names",
         {"p.yaml": PLAN.replace("patches: [floor]", "patches: 5")}),
    Case("plan patch as list", [*SOLVE, "--plan", "{tmp}/p.yaml"], "patch must be a patch's name",
         {"p.yaml": PLAN.replace("{start: 0, stop: 200, patch: floor}", "{start: 0, stop: 200, patch: [floor]}", 1)}),
    Case("plan huge horizon", [*SOLVE, "--plan", "{tmp}/p.yaml"], "horizon must be a positive integer of at most",
         {"p.yaml": PLAN.replace("horizon: 200", "horizon: 100000000000")}),
    Case("plan feet not mapping", [*SOLVE, "--plan", "{tmp}/p.yaml"], "'feet' must map each end-effector",
         {"p.yaml": "horizon: 200\nfeet: [FL]\n"}),
    Case("plan alias bomb", [*SOLVE, "--plan", "{tmp}/p.yaml"], "too many YAML aliases", {"p.yaml": BOMB}),
    Case("plan missing", [*SOLVE, "--plan", "{tmp}/none.yaml"], "cannot read plan file"),
    Case("plan wrong horizon", [*SOLVE, "--plan", "{tmp}/p.yaml"], "plan has 100 steps but the solver horizon is 200",
         {"p.yaml": PLAN.replace("horizon: 200", "horizon: 100").replace("stop: 200", "stop: 100")}),
    # ---- --out
    Case("out is a file", [*SOLVE, "-o", "{tmp}/f.txt"], "is a file, not a result directory", {"f.txt": "x"}),
    Case("out unwritable", [*SOLVE, "-o", "/proc/zoco-out"], "cannot write the result"),
    Case("out existing result", [*SOLVE, "-o", "{result}"], "already holds a result", needs_result=True),
    # ---- result directories
    Case("render half result", ["render", "{tmp}/half", "--no-video"], "is not a result directory",
         {"half/config.yaml": "task: trot\n"}),
    Case("report corrupt metrics", ["report", "{result}", "--no-render"], "metrics.json",
         {"result/metrics.json": "{not json"}, needs_result=True),
    Case("render corrupt trajectory", ["render", "{result}", "--no-video"], "trajectory.npz",
         {"result/trajectory.npz": "not a zip"}, needs_result=True),
    Case("warm start corrupt", [*SOLVE, "--warm-start", "{result}"], "warm_start: cannot read",
         {"result/trajectory.npz": "not a zip"}, needs_result=True),
    Case("render corrupt config", ["render", "{result}", "--no-video"], "config.yaml",
         {"result/config.yaml": "cost: [\n"}, needs_result=True),
    # ---- batch specs and datasets
    Case("spec integer grid key", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"],
         "grid keys must be config field names", {"s.yaml": "task: trot\ngrid: {1: [2]}\n"}),
    Case("spec not a mapping", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5"], "expected a mapping",
         {"s.yaml": "[1, 2]\n"}),
    Case("spec alias bomb", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5"], "too many YAML aliases",
         {"s.yaml": "task: trot\n" + BOMB}),
    Case("spec name markup", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"], "unknown config field 'x[/]'",
         {"s.yaml": "name: 'a[/]b'\ntask: trot\ngrid: {'x[/]': [1]}\n"}),
    Case("spec huge range", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"],
         "range has more than 1,000,000 values",
         {"s.yaml": "task: trot\ngrid: {seed: {range: [-1.0e+308, 1.0e+308]}}\n"}),
    Case("spec huge linspace", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"],
         "linspace takes [first, last, count], count 1 to 1,000,000",
         {"s.yaml": "task: trot\ngrid: {v_des.0: {linspace: [0, 1, 10000000000]}}\n"}),
    Case("spec huge product", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"],
         "1,000,000,000,000 combinations, more than 1,000,000 jobs",
         {"s.yaml": "task: trot\ngrid: {seed: {range: 1000000}, optimizer.samples: {range: [1, 1000001]}}\n"}),
    Case("spec infinite range", ["batch", "{tmp}/s.yaml", "-o", "{tmp}/d.h5", "--dry-run"],
         "range takes finite numbers", {"s.yaml": "task: trot\ngrid: {seed: {range: [0, .inf]}}\n"}),
    Case("dataset not hdf5", ["dataset", "info", "{tmp}/d.h5"], "is not a zoco dataset", {"d.h5": "text"}),
    Case("dataset without jobs", ["dataset", "info", "{tmp}/d.h5"], "has no jobs table", {"d.h5": H5_WITHOUT_JOBS}),
    # ---- robot files
    Case("robot nan gain", [*SOLVE, "--robot", "{tmp}/r.yaml"], "servo.kp: Input should be a finite number",
         {"r.yaml": "mjcf: r.xml\nend_effectors: {F: f}\nservo: {kp: .nan, kd: 1}\n"}),
    Case("robot missing mjcf", [*SOLVE, "--robot", "{tmp}/r.yaml"], "cannot be read",
         {"r.yaml": "mjcf: none.xml\nend_effectors: {F: f}\n"}),
    # ---- perturb files
    Case("perturb reversed range", ["replay", "{result}", "--perturb", "{tmp}/p.yaml"],
         "payload: a range [low, high] needs low <= high, got [0.3, 0.1]", {"p.yaml": "payload: [0.3, 0.1]\n"},
         needs_result=True),
    Case("perturb unknown patch", ["replay", "{result}", "--perturb", "{tmp}/p.yaml"],
         "perturb.friction: 'wall' is not a patch of scene 'flat'", {"p.yaml": "friction: {wall: 0.5}\n"},
         needs_result=True),
    Case("replay json folder missing", ["replay", "{result}", "--json", "{tmp}/none/r.json"],
         "--json: the folder", needs_result=True),
    # ---- closed loop
    Case("mpc knots above horizon", ["mpc", "trot", "--horizon", "4", "--knots", "6", "-q"],
         "knots (6) must be at most horizon (4)"),
    Case("mpc task and track", ["mpc", "trot", "--track", "{result}", "-q"],
         "name a task or --track a result, not both", needs_result=True),
    Case("mpc gpu backend", ["mpc", "trot", "-q", "-c", "{tmp}/m.yaml"], "zoco mpc plans on the cpu backend",
         {"m.yaml": "solve: {backend: mjx}\n"}),
    Case("mpc file not a mapping", ["mpc", "trot", "-q", "-c", "{tmp}/m.yaml"], "expected a mapping of mpc settings",
         {"m.yaml": "- 1\n"}),
    Case("mpc unknown setting", ["mpc", "trot", "-q", "-c", "{tmp}/m.yaml"], "horizn: Extra inputs are not permitted",
         {"m.yaml": "horizn: 30\n"}),
    Case("mpc track missing", ["mpc", "--track", "{tmp}/none", "-q"], "is not a result directory"),
]


if __name__ == "__main__":
    import signal
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_bad_inputs import outcome, solved_result

    def hung(*_):
        raise TimeoutError("no answer within 60 s")

    signal.signal(signal.SIGALRM, hung)  # a case that hangs (as alias bombs did) counts as not clean
    with tempfile.TemporaryDirectory() as tmp:
        result = solved_result(Path(tmp) / "result")
        clean = named = 0
        for i, case in enumerate(CASES):
            signal.alarm(60)
            code, message, traceback = outcome(case, Path(tmp) / f"case{i}", result)
            signal.alarm(0)
            ok = bool(code == 2 and message and not traceback)
            clean += ok
            named += ok and case.expected in message
            print(f"{'clean' if ok else 'NOT CLEAN':9s} {case.name}: exit {code}; {(message or traceback)[:150]!r}")
        print(f"{clean} of {len(CASES)} bad inputs end in a clean error; {named} with the expected message")
