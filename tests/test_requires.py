"""The `requires` marker of conftest.py: a missing component skips the test with its install
hint, and fails it under RRR_PIN_REQUIRE_ALL=1 (what CI sets), before any fixture runs."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent
FAKE_TESTS = '''
import pytest

import conftest

conftest.COMPONENTS["unobtainium"] = (lambda: False, "apt-get install unobtainium")
RAN = []


@pytest.fixture
def expensive():
    RAN.append("fixture")  # must not run for a test that is skipped or failed for a component
    yield


@pytest.mark.requires("unobtainium")
def test_needs_what_is_missing(expensive):
    pass


@pytest.mark.requires("linux-proc")
def test_needs_what_is_there():
    pass


def test_no_fixture_ran_for_the_missing_component():
    assert RAN == []
'''


def _session(tmp_path: Path, require_all: bool) -> subprocess.CompletedProcess:
    for name in ("conftest.py", "helpers.py"):
        shutil.copy(TESTS / name, tmp_path / name)
    (tmp_path / "test_fake.py").write_text(FAKE_TESTS)
    env = {k: v for k, v in os.environ.items() if k != "RRR_PIN_REQUIRE_ALL"}
    if require_all:
        env["RRR_PIN_REQUIRE_ALL"] = "1"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rsE", "-p", "no:cacheprovider",
         "-W", "ignore::pytest.PytestUnknownMarkWarning", "test_fake.py"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)


def test_a_missing_component_skips_with_its_install_hint(tmp_path):
    run = _session(tmp_path, require_all=False)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "2 passed, 1 skipped" in run.stdout
    assert "unobtainium is not installed (apt-get install unobtainium)" in run.stdout


def test_under_require_all_a_missing_component_is_a_failure(tmp_path):
    run = _session(tmp_path, require_all=True)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "2 passed, 1 error" in run.stdout
    assert "RRR_PIN_REQUIRE_ALL=1 but unobtainium is not installed" in run.stdout
