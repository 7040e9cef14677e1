from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data beside the clone (external maps: tests only, never training)."""
    if not SHARED_DATA.is_dir():
        pytest.fail(f"external test data not found at {SHARED_DATA}")
    return SHARED_DATA
