"""Find services by name: services/<name>/service.py defines `SERVICE = <Service subclass>`.

No list to maintain: a new folder with a service.py is a new `hearth run <name>`.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

from hearth.bus import keys
from hearth.runtime.service import REPO_ROOT, Service

SERVICES_DIR = REPO_ROOT / "services"


class UnknownService(LookupError):
    pass


def available() -> list[str]:
    """Names of the services that have a services/<name>/service.py."""
    return sorted(p.parent.name for p in SERVICES_DIR.glob("*/service.py") if not p.parent.name.startswith("_"))


def load(name: str) -> type[Service]:
    """The Service class of services/<name>/service.py (its SERVICE attribute)."""
    try:
        keys.segment(name, "service name")
    except keys.InvalidKey as e:
        raise UnknownService(str(e)) from None
    if name not in available():
        raise UnknownService(f"no service {name!r}; available: {', '.join(available()) or '(none)'}")
    module = importlib.import_module(f"services.{name}.service")
    cls = getattr(module, "SERVICE", None)
    if not (isinstance(cls, type) and issubclass(cls, Service)):
        raise UnknownService(f"services/{name}/service.py must define SERVICE = <a hearth.runtime.Service subclass>")
    if cls.name != name:
        raise UnknownService(f"services/{name}/service.py: SERVICE.name is {cls.name!r}, expected {name!r}")
    return cls


def module_dir(name: str) -> Path:
    return SERVICES_DIR / name


def summary(name: str) -> str:
    """First line of services/<name>/service.py's docstring, read without importing it."""
    try:
        doc = ast.get_docstring(ast.parse((SERVICES_DIR / name / "service.py").read_text())) or ""
    except SyntaxError as e:
        return f"(does not parse: {e})"
    return doc.strip().splitlines()[0] if doc.strip() else ""
