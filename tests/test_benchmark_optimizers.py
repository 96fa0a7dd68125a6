"""benchmarks/optimizers.py at a tiny budget: its records, table and figure, and variants that change more than
the optimizer."""

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "optimizers.py"


@pytest.fixture()
def comparison(monkeypatch):
    spec = importlib.util.spec_from_file_location("optimizers_benchmark", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "BUDGETS", {12800: (4, 2)})  # the 12.8k label, N 4 x K 2
    return module


def test_a_variant_given_as_config_sections_changes_the_model_and_is_recorded(comparison, tmp_path):
    variants = tmp_path / "variants.yaml"
    variants.write_text("plain: {name: cem, init_std: 0.3}\n"
                        "damped: {optimizer: {name: cem, init_std: 0.3}, model: {contact_dampratio: 3.0}}\n")
    out = tmp_path / "records.json"
    comparison.main(["--variants-file", str(variants), "--variants", "plain", "damped", "--gaits", "pronk",
                    "--seeds", "0", "--budgets", "12800", "--threads", "1", "--json", str(out)])
    plain, damped = json.loads(out.read_text())
    assert (plain["optimizer"], damped["optimizer"]) == ("plain", "damped")
    assert plain["settings"] == damped["settings"] == {"name": "cem", "init_std": 0.3}
    assert "other_settings" not in plain and damped["other_settings"] == {"model": {"contact_dampratio": 3.0}}
    assert (plain["samples"], plain["iterations"], plain["rollouts"]) == (4, 2, 12800)
    assert damped["cost"] != plain["cost"]  # same samples, other contact physics
    table = out.with_suffix(".md").read_text()
    assert "| pronk (paper 0.02) | plain |" in table and "| pronk (paper 0.02) | damped |" in table
    assert out.with_suffix(".png").stat().st_size > 0


def test_a_variant_given_as_an_optimizer_section_is_that_section(comparison):
    assert comparison.sections({"name": "mppi", "temperature": 2.0}) == {"optimizer": {"name": "mppi",
                                                                                     "temperature": 2.0}}
    assert comparison.sections(comparison.VARIANTS["cem-damped"])["model"] == {"contact_dampratio": 3.0}


def test_the_default_variant_runs_each_gait_task_on_its_own_defaults(comparison):
    import zoco

    for gait in ("trot", "pronk"):
        config = comparison.config_of(comparison.VARIANTS["default"], gait, 3, 12800, 1)
        default = zoco.get_task(gait).default_config()
        assert config == default.updated({"optimizer": {"samples": 4, "iterations": 2}, "seed": 3, "threads": 1})
    assert (config.optimizer.name, config.optimizer.noise_exponent) == ("mcem", -0.5)  # the pronk's


def test_the_table_gives_mean_and_worst_per_budget_and_the_last_budgets_cost_only(comparison):
    def record(label, budget, error, cost):
        return {"optimizer": label, "gait": "trot", "rollouts": budget, "mean_contact_error": error, "cost": cost}

    records = [record("cem", 12800, 0.1, 900.0), record("cem", 12800, 0.2, 700.0),
               record("cem", 51200, 0.01, 300.0), record("cem", 51200, 0.03, 200.0),
               record("mppi", 12800, 0.3, 1000.0)]
    lines = comparison.table(records, ["cem", "mppi"], ["trot"], [12800, 51200], "t").splitlines()
    assert lines[2] == "| gait | optimizer | 12.8k rollouts | 51.2k rollouts | mean cost at 51.2k |"
    assert lines[4] == "| trot (paper 0.02) | cem | 0.1500 (0.2000) | 0.0200 (0.0300) | 250.0 |"
    assert lines[5] == "| trot (paper 0.02) | mppi | 0.3000 (0.3000) |  |  |"  # no 51.2k run: no cost either
