import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "cases")


@pytest.fixture(scope="session")
def case():
    """Load a case module by name: case('poiseuille_2d')."""
    from sphdem.case import load_case
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_case(os.path.join(CASES, f"{name}.py"))
        return cache[name]
    return get


@pytest.fixture(scope="session")
def run_case():
    """Run a case quietly with overrides; returns (summary, simulation)."""
    from sphdem.run import run_case as _run

    def go(module, sets=None, out=None, restart=None):
        return _run(module, sets or {}, out=out, restart=restart, progress=False)
    return go
