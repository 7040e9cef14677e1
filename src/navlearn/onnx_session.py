"""The one place where onnxruntime sessions are opened, for both exported models (the neural
global planner and the learned DWA's selector): CPU provider, `threads` intra-op threads, one
inter-op thread; and the quiet wrapper of both exports."""

from __future__ import annotations

import contextlib
import io
import logging
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from navlearn import inputs
from navlearn.errors import NavlearnError, first_line

MAX_MODEL_BYTES = 256 << 20
"""Most bytes of an ONNX file [bytes] (navlearn's exports are 0.1-1.5 MB)."""

STANDARD_DOMAINS = ("", "ai.onnx")
"""The operator sets a graph may use here: ONNX's own (no custom or contrib operators)."""

MAX_RUN_BYTES = 2 << 30
"""Most bytes the tensors of this process's onnxruntime sessions may hold at once [bytes]: one
memory arena, shared by every session opened here, refuses an allocation past it, so a crafted
graph whose ConstantOfShape, Expand, Range or Resize claims gigabytes fails its `run` instead of
taking them. The shipped planner's pass at the largest window side (1024) needs 0.4-0.65 GB of
it. Kernels' own scratch memory lies outside the arena (Resize's reached about 3x its output)."""

DIGEST_KEY = "navlearn_graph_sha256"
"""The metadata key of an export's graph digest (`graph_digest`): ONNX files carry no checksum,
and a flipped bit in a weight loaded and planned, finite but wrong."""

_arena_lock = threading.Lock()
_arena_registered = False


def graph_problem(graph: Any, functions: Any) -> str:
    """Why navlearn will not run an ONNX graph ("" if it will): a loop or branch (a node with a
    subgraph: a crafted Loop ran for ever), a custom operator, model-local functions, which could
    hide either, or weights in external files (navlearn's exports hold theirs; a graph read from
    bytes would find them from the working directory). Operators that size a tensor from the
    graph's data (ConstantOfShape, Expand, Range, Tile) stay allowed: the exports of torch's
    exporters use them; what a crafted one claims is bounded when it runs (MAX_RUN_BYTES). Sparse
    tensors are refused: onnxruntime expands them whole when it opens the graph, a few bytes
    declaring gigabytes."""
    from onnx import AttributeProto, TensorProto

    if len(functions):
        return "it defines its own functions"
    if len(graph.sparse_initializer):
        return "it holds sparse tensors"
    tensors = list(graph.initializer)
    for node in graph.node:
        if node.domain not in STANDARD_DOMAINS:
            return f"it uses the custom operator {node.domain}.{node.op_type}"
        if any(a.type in (AttributeProto.GRAPH, AttributeProto.GRAPHS) for a in node.attribute):
            return f"it loops or branches ({node.op_type})"
        if any(a.type in (AttributeProto.SPARSE_TENSOR, AttributeProto.SPARSE_TENSORS) for a in node.attribute):
            return f"it holds sparse tensors ({node.op_type})"
        tensors += [a.t for a in node.attribute if a.type == AttributeProto.TENSOR]
    if any(t.data_location == TensorProto.EXTERNAL for t in tensors):  # a file beside it, or anywhere
        return "its weights lie in external files"
    return ""


def graph_digest(graph: Any) -> str:
    """SHA-256 (hex) of an ONNX graph's serialised bytes: its nodes and weights, not the model's
    metadata that holds it."""
    import hashlib

    return hashlib.sha256(graph.SerializeToString()).hexdigest()


def _register_arena(ort: Any) -> None:
    """Once per process: the CPU memory arena of MAX_RUN_BYTES that sessions opened with
    `session.use_env_allocators` allocate from (grown by powers of two: growing by each request
    fragmented it until side-1024 passes failed under 1 GiB)."""
    global _arena_registered
    with _arena_lock:
        if not _arena_registered:
            memory = ort.OrtMemoryInfo("Cpu", ort.OrtAllocatorType.ORT_ARENA_ALLOCATOR, 0, ort.OrtMemType.DEFAULT)
            ort.create_and_register_allocator(memory, ort.OrtArenaCfg(MAX_RUN_BYTES, 0, -1, -1))
            _arena_registered = True


def cpu_session(path: Path, threads: int = 1) -> Any:
    """An onnxruntime InferenceSession of `path` (a regular file of at most MAX_MODEL_BYTES, with
    no `graph_problem` and, where it has one, its graph's digest (DIGEST_KEY), read once) on the
    CPU, its tensors in the process's arena of MAX_RUN_BYTES; constants are not folded when it
    opens (onnxruntime would compute a crafted ConstantOfShape there, outside any arena), so they
    are computed in `run`, within it. NavlearnError when onnx or onnxruntime is not installed, the
    graph is refused or damaged; onnx's or onnxruntime's own error when the file is not an ONNX
    model (callers name the kind of file they expected)."""
    try:
        import onnx
        import onnxruntime as ort
    except ImportError:
        raise NavlearnError(f"{path}: an ONNX model needs onnx and onnxruntime (pip install navlearn[learn])") from None
    data = inputs.read_bytes(path, MAX_MODEL_BYTES)
    model = onnx.load_from_string(data)
    if problem := graph_problem(model.graph, model.functions):
        raise NavlearnError(f"{path}: refused the graph: {problem}")
    expected = next((p.value for p in model.metadata_props if p.key == DIGEST_KEY), None)
    if expected is not None and expected != graph_digest(model.graph):  # files without one: other exporters'
        raise NavlearnError(f"{path}: the model is damaged: its graph differs from the one exported ({DIGEST_KEY})")
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.log_severity_level = 4  # fatal only: a failing run is one line of navlearn's, not ORT's coloured log
    _register_arena(ort)
    options.add_session_config_entry("session.use_env_allocators", "1")
    return ort.InferenceSession(
        data, options, providers=["CPUExecutionProvider"], disabled_optimizers=["ConstantFolding"]
    )


def run_failure(exc: Exception) -> str:
    """onnxruntime's error of a failed `run` as one line of at most ~300 characters: its first
    line, the middle left out when longer (the arena's "Available memory ... requested bytes"
    comes at the end of it)."""
    line = first_line(exc)
    return line if len(line) <= 300 else f"{line[:100]} ... {line[-190:]}"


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


def export_module(
    module: Any,
    args: tuple[Any, ...],
    names: tuple[list[str], list[str]],
    dynamic_shapes: dict[str, Any],
    metadata: dict[str, str],
    out: Path,
    starting: Callable[[], None] | None = None,
) -> Path:
    """Export a torch module (in eval mode) on example `args` with torch's exporter to the ONNX
    file `out` (atomically), its (input, output) `names`, `dynamic_shapes` and `metadata` (the
    file's metadata_props, with the graph's digest under DIGEST_KEY, which `cpu_session` checks),
    without the exporter's stack traces (the source files' paths, so an export is the same file
    wherever navlearn is installed); `starting` is called once the output
    can be written, before the ~10 s export. Returns `out`."""
    import onnx
    import torch

    from navlearn.atomic import atomic_path

    with atomic_path(out, suffix=".onnx") as tmp, quiet_export():
        if starting is not None:
            starting()
        program = torch.onnx.export(
            module.eval(),
            args,
            input_names=names[0],
            output_names=names[1],
            dynamic_shapes=dynamic_shapes,
            verbose=False,
        )
        assert program is not None
        proto = program.model_proto
        for node in proto.graph.node:  # where torch's exporter ran (file paths): the file is the same anywhere
            kept = [p for p in node.metadata_props if p.key != "pkg.torch.onnx.stack_trace"]
            del node.metadata_props[:]
            node.metadata_props.extend(kept)
        for key, value in {**metadata, DIGEST_KEY: graph_digest(proto.graph)}.items():
            entry = proto.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(proto, str(tmp))
    return out
