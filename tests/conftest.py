from pathlib import Path

import pytest

EXTERNAL_DATA = Path(__file__).resolve().parent / "data" / "external"


@pytest.fixture(scope="session")
def external_data() -> Path:
    """tests/data/external: maps, scenarios, BARN worlds and a laser log that nobody on this project
    drew, with their sources and licenses in its README.md (tests only, never training)."""
    if not EXTERNAL_DATA.is_dir():
        pytest.fail(f"external test data not found at {EXTERNAL_DATA}")
    return EXTERNAL_DATA
