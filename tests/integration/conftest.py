"""Fixtures for the fault tests: `link_proxy(target_port)` -> a LinkProxy (link_proxy.py), closed after."""

import importlib.util
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location("hearth_link_proxy", Path(__file__).with_name("link_proxy.py"))
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
LinkProxy = _mod.LinkProxy


@pytest.fixture
def link_proxy():
    made = []

    def make(target_port: int) -> LinkProxy:
        made.append(LinkProxy(target_port))
        return made[-1]

    yield make
    for p in made:
        p.close()
