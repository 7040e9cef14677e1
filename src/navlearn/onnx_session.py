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

STANDARD_DOMAINS = ("", "ai.onnx")
"""The operator sets a graph may use here: ONNX's own (no custom or contrib operators)."""


def graph_problem(graph: Any, functions: Any) -> str:
    """Why navlearn will not run an ONNX graph ("" if it will): a loop or branch (a node with a
    subgraph: a crafted Loop ran for ever), a custom operator, model-local functions, which could
    hide either, or weights in external files (navlearn's exports hold theirs; a graph read from
    bytes would find them from the working directory). Operators that size a tensor from the
    graph's data (ConstantOfShape, Expand, Range, Tile) stay allowed: the exports of torch's
    exporters use them, and a crafted one can still claim gigabytes."""
    from onnx import AttributeProto, TensorProto

    if len(functions):
        return "it defines its own functions"
    tensors = list(graph.initializer)
    for node in graph.node:
        if node.domain not in STANDARD_DOMAINS:
            return f"it uses the custom operator {node.domain}.{node.op_type}"
        if any(a.type in (AttributeProto.GRAPH, AttributeProto.GRAPHS) for a in node.attribute):
            return f"it loops or branches ({node.op_type})"
        tensors += [a.t for a in node.attribute if a.type == AttributeProto.TENSOR]
    if any(t.data_location == TensorProto.EXTERNAL for t in tensors):  # a file beside it, or anywhere
        return "its weights lie in external files"
    return ""


def cpu_session(path: Path, threads: int = 1) -> Any:
    """An onnxruntime InferenceSession of `path` (a regular file of at most MAX_MODEL_BYTES, with
    no `graph_problem`, read once) on the CPU. NavlearnError when onnx
    or onnxruntime is not installed or the graph is refused; onnx's or onnxruntime's own error when
    the file is not an ONNX model (callers name the kind of file they expected)."""
    try:
        import onnx
        import onnxruntime as ort
    except ImportError:
        raise NavlearnError(f"{path}: an ONNX model needs onnx and onnxruntime (pip install navlearn[learn])") from None
    data = inputs.read_bytes(path, MAX_MODEL_BYTES)
    model = onnx.load_from_string(data)
    if problem := graph_problem(model.graph, model.functions):
        raise NavlearnError(f"{path}: refused the graph: {problem}")
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.log_severity_level = 4  # fatal only: a failing run is one line of navlearn's, not ORT's coloured log
    return ort.InferenceSession(data, options, providers=["CPUExecutionProvider"])


def run_options() -> Any:
    """Fresh onnxruntime RunOptions: setting `terminate` on them from another thread stops a
    `run` given them between two operators (it raises onnxruntime's Fail)."""
    import onnxruntime as ort

    run = ort.RunOptions()
    run.log_severity_level = 4  # as the session's
    return run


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
