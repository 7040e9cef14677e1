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

from navlearn import inputs
from navlearn.errors import NavlearnError

MAX_MODEL_BYTES = 256 << 20
"""Most bytes of an ONNX file [bytes] (navlearn's exports are 0.1-1.5 MB)."""

EXPORTED_OPS = frozenset(
    [
        "Add",
        "Cast",
        "Concat",
        "Conv",
        "Div",
        "Expand",
        "Gemm",
        "Mul",
        "Range",
        "ReduceSum",
        "Relu",
        "Reshape",
        "Resize",
        "Shape",
        "Slice",
        "Squeeze",
        "Sub",
        "Unsqueeze",
        "Constant",
        "Identity",
        "Gather",
        "MatMul",
        "Transpose",
        "Flatten",
        "Softmax",
        "Sigmoid",
        "Tanh",
        "Clip",
        "Neg",
        "Sqrt",
        "Max",
        "Min",
    ]
)
"""The operators an ONNX graph may use here: those of navlearn's two exports (torch 2.13) and a
few plain ones other exporter versions write. None loops, branches or makes a tensor of a size
read from the graph's data (Loop, If, Scan, ConstantOfShape, Tile: a crafted graph could run
forever or fill the memory); Expand, Range and Resize, which the exports need, still can."""


def cpu_session(path: Path, threads: int = 1) -> Any:
    """An onnxruntime InferenceSession of `path` (a regular file of at most MAX_MODEL_BYTES, its
    operators in EXPORTED_OPS, no external data) on the CPU. NavlearnError when onnxruntime is
    not installed or the graph uses other operators; onnx's or onnxruntime's own error when the
    file is not an ONNX model (callers name the kind of file they expected)."""
    try:
        import onnx
        import onnxruntime as ort
    except ImportError:
        raise NavlearnError(f"{path}: an ONNX model needs onnx and onnxruntime (pip install navlearn[learn])") from None
    data = inputs.read_bytes(path, MAX_MODEL_BYTES)
    graph = onnx.load_from_string(data).graph
    refused = sorted({n.op_type if n.domain in ("", "ai.onnx") else f"{n.domain}.{n.op_type}" for n in graph.node})
    refused = [op for op in refused if op not in EXPORTED_OPS]
    if refused:
        raise NavlearnError(
            f"{path}: refused the graph: it uses operators navlearn's exported models do not ({', '.join(refused)})"
        )
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    return ort.InferenceSession(data, options, providers=["CPUExecutionProvider"])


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
