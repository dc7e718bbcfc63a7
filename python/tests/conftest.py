"""Shared fixtures: the CLI's demo inputs and its encode of them."""
import os
import subprocess

import pytest


def cli():
    path = os.environ.get("CAGER_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("CAGER_CLI (the built cager tool) is not set")
    return path


@pytest.fixture(scope="session")
def demo_dir(tmp_path_factory):
    """`cager demo -o DIR`: input/{bar.obj,bar.pc2,cage.obj} and the CLI's encode in encoded/."""
    out = tmp_path_factory.mktemp("demo")
    run_cli("demo", "-o", str(out), "--frames", "12", "--resolution", "40")
    return out


def run_cli(*args):
    r = subprocess.run([cli(), *args], capture_output=True, text=True)
    assert r.returncode == 0, f"cager {' '.join(args)}: {r.stderr}"
