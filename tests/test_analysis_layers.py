"""rrr_pin.analysis sits on layer 3: it imports errors, conventions, fast and model only, and
the model modules it builds on never import it."""

import ast
from pathlib import Path

import rrr_pin

PACKAGE = Path(rrr_pin.__file__).parent
ALLOWED = {"errors", "conventions", "fast", "model", "analysis"}


def imported_subpackages(path: Path, package: str) -> set[str]:
    """The rrr_pin subpackages/modules a file imports (relative or absolute, any depth)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] == "rrr_pin" and len(parts) > 1:
                    found.add(parts[1])
            elif node.level == 1:
                found.add(package)
            else:
                found.add((node.module or "").split(".")[0] or package)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "rrr_pin" and len(parts) > 1:
                    found.add(parts[1])
    return found


def test_analysis_imports_only_lower_layers():
    for path in (PACKAGE / "analysis").glob("*.py"):
        assert imported_subpackages(path, "analysis") <= ALLOWED, path.name


def test_the_model_does_not_import_analysis():
    for path in (PACKAGE / "model").glob("*.py"):
        assert "analysis" not in imported_subpackages(path, "model"), path.name
