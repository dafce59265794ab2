"""Shared helpers for the Python tests (kept small on purpose).

- `curvbake_exe`: path to the curvbake binary ($CURVBAKE_BIN, else target/release/curvbake);
  missing binary -> the test fails (it never silently skips).
- `bench_exe`: the developer bench binary ($CURVBAKE_BENCH_BIN, else target/release/curvbake-bench),
  the same way.
- `out_dir`: a fresh temporary folder for a test's outputs.
- `require(module)`: imports a module; when it is missing the test FAILS under
  CURVBAKE_REQUIRE_ALL=1 (what CI sets) and is skipped otherwise (a developer machine).
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def require(module: str):
    """Imports `module`, failing (CI) or skipping (local) the calling test when it is absent."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        if os.environ.get("CURVBAKE_REQUIRE_ALL") == "1":
            pytest.fail(f"required Python package '{module}' is missing: {e}", pytrace=False)
        pytest.skip(f"'{module}' not installed (set CURVBAKE_REQUIRE_ALL=1 to make this a failure)")


@pytest.fixture(name="require")
def require_fixture():
    """`require` as a fixture, for tests that prefer not to import conftest."""
    return require


@pytest.fixture(scope="session")
def curvbake_exe() -> Path:
    """The curvbake binary the tests run; fails the test when it does not exist."""
    path = Path(os.environ.get("CURVBAKE_BIN") or REPO / "target" / "release" / "curvbake")
    if not path.is_file():
        pytest.fail(f"curvbake binary not found at {path} (cargo build --release or set CURVBAKE_BIN)", pytrace=False)
    return path


@pytest.fixture(scope="session")
def bench_exe() -> Path:
    """The curvbake-bench binary (crates/bench); fails the test when it does not exist."""
    path = Path(os.environ.get("CURVBAKE_BENCH_BIN") or REPO / "target" / "release" / "curvbake-bench")
    if not path.is_file():
        pytest.fail(f"curvbake-bench not found at {path} (cargo build --release --bin curvbake-bench or set "
                    "CURVBAKE_BENCH_BIN)", pytrace=False)
    return path


@pytest.fixture
def out_dir(tmp_path: Path) -> Path:
    """A fresh folder for the outputs of one test."""
    d = tmp_path / "out"
    d.mkdir()
    return d
