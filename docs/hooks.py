"""mkdocs hook: pages made from files outside docs/ at build time.

- ``index.md`` is the README; ``benchmarks.md`` is benchmarks/RESULTS.md;
- ``cli.md`` is `rrr_pin.cli.main.help_markdown()`, the parser's own help;
- ``notebooks/*.ipynb`` are the repository's notebooks (mkdocs-jupyter renders them).

Links between these files are written for the repository (``docs/design.md``,
``../benchmarks/RESULTS.md``); `on_page_markdown` points them at the site's pages.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
_COPIED = {"index.md": "README.md", "benchmarks.md": "benchmarks/RESULTS.md"}
_LINK = re.compile(r"\]\((?!https?:|#|mailto:)([^)#\s]+)(#[^)\s]*)?\)")


def _repo_path(page_uri: str) -> str:
    """The repository path of the site page `page_uri`."""
    if page_uri in _COPIED:
        return _COPIED[page_uri]
    return page_uri if page_uri.startswith("notebooks/") else f"docs/{page_uri}"


def _site_path(repo_path: str) -> str | None:
    """The site page of the repository file `repo_path`, or None when it has none."""
    for page, source in _COPIED.items():
        if source == repo_path:
            return page
    if repo_path.startswith("docs/"):
        return repo_path.removeprefix("docs/")
    return repo_path if repo_path.startswith("notebooks/") else None


@event_priority(50)  # before mkdocs-jupyter's on_files, which claims the notebooks
def on_files(files, config):
    """Add the generated pages and the notebooks to the site's files."""
    from rrr_pin.cli.main import help_markdown

    for page, source in _COPIED.items():
        files.append(File.generated(config, page,
                                    content=(ROOT / source).read_text(encoding="utf-8")))
    files.append(File.generated(config, "cli.md", content=help_markdown()))
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        files.append(File(f"notebooks/{notebook.name}", src_dir=str(ROOT),
                          dest_dir=config.site_dir, use_directory_urls=config.use_directory_urls))
    return files


def on_page_markdown(markdown, page, config, files):
    """Point links written between repository files at the pages made from them."""
    here = posixpath.dirname(_repo_path(page.file.src_uri))
    page_dir = posixpath.dirname(page.file.src_uri)

    def relink(match: re.Match) -> str:
        target = posixpath.normpath(posixpath.join(here, match.group(1)))
        site = _site_path(target)
        if site is None:
            return match.group(0)
        return f"]({posixpath.relpath(site, page_dir or '.')}{match.group(2) or ''})"

    return _LINK.sub(relink, markdown)
