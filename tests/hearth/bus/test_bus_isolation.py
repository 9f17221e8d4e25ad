"""Import rules of ARCHITECTURE.md: zenoh only in hearth/bus/zenoh_bus.py; models, data and eval
never import the bus (or zenoh), so they train and score offline."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SOURCES = [p for d in ("hearth", "services", "sim_robot", "benchmarks") for p in sorted((ROOT / d).rglob("*.py"))]


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def test_sources_found():
    assert len(SOURCES) > 20 and ROOT / "hearth" / "bus" / "zenoh_bus.py" in SOURCES


def test_only_zenoh_bus_imports_zenoh():
    offenders = [str(p.relative_to(ROOT)) for p in SOURCES if p.name != "zenoh_bus.py" or p.parent.name != "bus"
                 if any(m == "zenoh" or m.startswith("zenoh.") for m in imported_modules(p))]
    assert offenders == []


@pytest.mark.parametrize("package", ["model", "data", "eval"])
def test_offline_packages_do_not_import_the_bus(package):
    offenders = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "hearth" / package).rglob("*.py"))
                 if any(m.split(".")[:2] == ["hearth", "bus"] or m.split(".")[0] == "zenoh"
                        for m in imported_modules(p))]
    assert offenders == []
