from pathlib import Path

import pytest

from navlearn.planning.neural.dataset import generate_dataset, preset


@pytest.fixture(scope="session")
def expert(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny expert dataset (read-only: copy it before breaking it)."""
    out = tmp_path_factory.mktemp("expert")
    generate_dataset(preset("tiny"), out, progress=False)
    return out
