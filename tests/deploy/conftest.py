"""The link_proxy fixture of tests/integration/conftest.py, shared here (a cuttable hub-cloud link)."""

import importlib.util
from pathlib import Path

_path = Path(__file__).resolve().parents[1] / "integration" / "conftest.py"
_spec = importlib.util.spec_from_file_location("hearth_integration_conftest", _path)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
link_proxy = _mod.link_proxy
