"""Every bad input of the corpus (`bad_inputs.py`) ends in one clean error line that says what is wrong."""

import os
import shutil
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from bad_inputs import CASES, H5_WITHOUT_JOBS, Case
from zoco.cli import app

runner = CliRunner()


def solved_result(path: Path) -> Path:
    result = runner.invoke(app, ["solve", "trot", "-n", "4", "-k", "1", "--threads", "1", "--quiet", "-o", str(path)])
    assert result.exit_code == 0, result.output
    return path


def outcome(case: Case, folder: Path, result: Path) -> tuple[int, str, str]:
    """(exit status, the error line, a traceback's text if one came out) of `case` run in `folder`."""
    folder.mkdir(parents=True)
    if case.needs_result:
        shutil.copytree(result, folder / "result")
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if content == H5_WITHOUT_JOBS:
            with h5py.File(path, "w") as f:
                f.attrs["format"] = "zoco-dataset"
        else:
            path.write_text(content)
    argv = [a.format(tmp=folder, result=folder / "result") for a in case.argv]
    here = Path.cwd()
    os.chdir(folder)  # an input that wrongly succeeds writes its default `runs/` here, not beside the tests
    try:
        run = runner.invoke(app, argv)
    finally:
        os.chdir(here)
    errors = [line for line in run.output.splitlines() if line.startswith("error: ")]
    traceback = "" if run.exception is None or isinstance(run.exception, SystemExit) else repr(run.exception)
    return run.exit_code, errors[0] if len(errors) == 1 else "", traceback


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return solved_result(tmp_path_factory.mktemp("solved") / "result")


def test_the_corpus_is_large():
    assert len(CASES) >= 40 and len({case.name for case in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_a_bad_input_ends_in_one_clean_error(case, result, tmp_path):
    code, message, traceback = outcome(case, tmp_path / "case", result)
    assert traceback == "" and code == 2, (code, message, traceback)
    assert case.expected in message, message
