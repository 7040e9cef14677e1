"""The one place where onnxruntime sessions are opened, for both exported models (the neural
global planner and the learned DWA's selector): CPU provider, `threads` intra-op threads, one
inter-op thread; and the quiet wrapper of both exports."""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from navlearn.errors import NavlearnError


def cpu_session(path: Path, threads: int = 1) -> Any:
    """An onnxruntime InferenceSession of `path` on the CPU. NavlearnError when onnxruntime is not
    installed; onnxruntime's own error when the file is not an ONNX model (callers name the kind
    of file they expected)."""
    try:
        import onnxruntime as ort
    except ImportError:
        raise NavlearnError(f"{path}: an ONNX model needs onnxruntime (pip install onnxruntime)") from None
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def run_options() -> Any:
    """Fresh onnxruntime RunOptions: setting `terminate` on them from another thread stops a
    `run` given them between two operators (it raises onnxruntime's Fail)."""
    import onnxruntime as ort

    return ort.RunOptions()


@contextmanager
def quiet_export() -> Iterator[None]:
    """torch.onnx.export without its log lines and warnings (torchvision, deduplication, axis
    names): they concern the exporter, not the user's model."""
    loggers = [
        logging.getLogger(name) for name in ("torch.onnx", "torch.export", "torch._dynamo", "onnxscript", "onnx_ir")
    ]
    levels = [log.level for log in loggers]
    for log in loggers:
        log.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            yield
    finally:
        for log, level in zip(loggers, levels, strict=True):
            log.setLevel(level)
