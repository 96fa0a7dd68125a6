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
