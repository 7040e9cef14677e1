"""A disk that fills while a checkpoint is written is the OSError it is, naming the file (torch's
own writer said "RuntimeError: [enforce fail at inline_container.cc:672] . unexpected pos"), and
the old checkpoint stays."""

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import resource, signal, sys
import torch
from navlearn.checkpoint import save_torch
path = sys.argv[1]
save_torch(path, {"format": "old", "w": torch.zeros(10)})
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG, as a full disk with ENOSPC
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))
try:
    save_torch(path, {"format": "new", "w": torch.zeros(100_000)})
except OSError as exc:
    print(type(exc).__name__, exc.filename, exc.strerror)
"""


def test_a_checkpoint_that_does_not_fit_is_an_os_error_naming_it(tmp_path: Path):
    path = tmp_path / "last.pt"
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"OSError {path} File too large", out.stdout
    import torch

    assert torch.load(path, weights_only=True)["format"] == "old"  # the previous checkpoint is whole
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]  # no temporary file left
