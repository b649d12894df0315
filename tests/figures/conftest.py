"""One headless ``ispace-viz figures --json`` run shared by the figure tests."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="session")
def figures_run(tmp_path_factory):
    """(output folder, the parsed --json object) of one run of every figure."""
    out = tmp_path_factory.mktemp("figures")

    def strict(const):
        raise ValueError(f"non-strict JSON constant {const}")

    p = run_cli("figures", "--out", str(out), "--json", "--quiet", timeout=900)
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout, parse_constant=strict)


@pytest.fixture(scope="session")
def by_name(figures_run):
    return {f["name"]: f for f in figures_run[1]["figures"]}
