"""The documentation site builds with `mkdocs build --strict` (a warning is an error): the API
reference from the docstrings, the CLI help page from the parser, the notebooks executed."""

import html
import inspect
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import rrr_pin
from rrr_pin import Robot
from rrr_pin.cli.main import subcommand_parsers

ROOT = Path(__file__).resolve().parent.parent
pytestmark = [pytest.mark.requires("mkdocs"), pytest.mark.slow]


def _text(page: Path) -> str:
    """The visible text of an HTML page, whitespace collapsed."""
    body = re.sub(r"<script.*?</script>|<style.*?</style>", " ", page.read_text("utf-8"),
                  flags=re.S)
    return " ".join(html.unescape(re.sub(r"<[^>]+>", "", body)).split())


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built into a temporary directory."""
    out = tmp_path_factory.mktemp("site")
    # the notebooks' kernels run in notebooks/: give them the rrr_pin these tests import
    source = str(Path(rrr_pin.__file__).resolve().parents[1])
    path = os.pathsep.join(filter(None, [source, os.environ.get("PYTHONPATH")]))
    env = dict(os.environ, MPLBACKEND="Agg", NO_MKDOCS_2_WARNING="1", PYTHONPATH=path)
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"mkdocs build --strict failed:\n{run.stderr[-4000:]}"
    return out


def test_api_page_has_robot_and_its_docstring(site):
    page = site / "api" / "rrr_pin" / "index.html"
    assert 'id="rrr_pin.Robot"' in page.read_text("utf-8")
    first_line = inspect.getdoc(Robot).splitlines()[0].replace("`", "")
    assert " ".join(first_line.split()) in _text(page)


@pytest.mark.parametrize("package", ["model", "analysis", "control", "sim", "study", "sweep",
                                     "viewer", "servo", "interop"])
def test_each_subpackage_has_an_api_page(site, package):
    page = (site / "api" / package / "index.html").read_text("utf-8")
    assert f'id="rrr_pin.{package}"' in page


def test_cli_page_has_every_subcommand(site):
    text = _text(site / "cli" / "index.html")
    for name, parser in subcommand_parsers().items():
        assert f"rrr-pin {name}" in text
        for action in parser._actions:  # argparse keeps its options in this list only
            for option in action.option_strings:
                assert option in text, f"rrr-pin {name} {option}"


def test_notebooks_are_rendered_executed(site):
    # the committed notebooks carry no outputs: a figure in the page means the build ran them
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = site / "notebooks" / notebook.stem / "index.html"
        assert page.exists(), notebook.name
    stored = json.loads((ROOT / "notebooks" / "02_controllers.ipynb").read_text("utf-8"))
    assert not any(cell.get("outputs") for cell in stored["cells"])
    assert "data:image/png" in (site / "notebooks" / "02_controllers" / "index.html").read_text()
    # the viewer notebook leaves a frozen scene behind its closed server
    assert "<iframe srcdoc=" in (site / "notebooks" / "03_viewer" / "index.html").read_text()


def test_repository_links_point_at_site_pages(site):
    # README and docs link to each other as repository files (docs/design.md, ../benchmarks/)
    index = (site / "index.html").read_text("utf-8")
    assert 'href="design/"' in index and 'href="benchmarks/"' in index
