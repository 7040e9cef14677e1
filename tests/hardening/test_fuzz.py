"""Property-based fuzzing of every reader (map_server, MovingAI, BARN, scenario, robot and DWA
YAML, model files, CARMEN logs, dataset folders): any input gives a valid object or a one-line
NavlearnError, without warnings, within a time bound (hypothesis' deadline) and, for the map
readers, a memory bound (peak traced allocation).

CI runs a small budget (a few seconds in all), derandomized (the same examples every run, so
that a run cannot fail by the draw). Maintainers run the long, random one with, e.g.,
    NAVLEARN_FUZZ_EXAMPLES=2000 python -m pytest tests/hardening/test_fuzz.py -p no:cacheprovider
(NAVLEARN_FUZZ_EXAMPLES: examples per reader; NAVLEARN_FUZZ_DEADLINE_S: seconds per input).
"""

import io
import json
import os
import shutil
import tempfile
import tracemalloc
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from navlearn.config import load_yaml
from navlearn.control.dwa import DWAConfig
from navlearn.control.kinematics import RobotProfile
from navlearn.errors import NavlearnError
from navlearn.maps import GridMap, load_map, read_movingai_scenarios
from navlearn.sim.scenarios import Scenario, load_scenario

EXAMPLES = int(os.environ.get("NAVLEARN_FUZZ_EXAMPLES", "15"))
DEADLINE = timedelta(seconds=float(os.environ.get("NAVLEARN_FUZZ_DEADLINE_S", "10")))
MEMORY_BOUND = 64 * 2**20
"""Peak bytes a map reader may allocate on a fuzzed input of at most a few kB."""
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=DEADLINE,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
    database=None,
    derandomize="NAVLEARN_FUZZ_EXAMPLES" not in os.environ,
)


@contextmanager
def folder() -> Iterator[Path]:
    d = Path(tempfile.mkdtemp(prefix="navlearn_fuzz_"))
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


def valid_or_navlearn_error(read: Callable[[], Any], check: Callable[[Any], None], memory: bool = False) -> None:
    """The property: read() returns an object that passes check, or raises a one-line
    NavlearnError; no RuntimeWarning or UserWarning either way."""
    if memory:
        tracemalloc.start()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = read()
            except NavlearnError as exc:
                assert str(exc) and "\n" not in str(exc), repr(exc)
                return
            finally:
                noisy = [str(w.message) for w in caught if issubclass(w.category, (RuntimeWarning, UserWarning))]
                assert not noisy, noisy
    finally:
        if memory:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            assert peak < MEMORY_BOUND, f"peak allocation {peak} bytes"
    check(result)


def valid_grid(grid: GridMap) -> None:
    assert isinstance(grid, GridMap) and grid.data.dtype == np.int8 and grid.data.ndim == 2
    assert grid.data.size > 0 and ((grid.data >= -1) & (grid.data <= 100)).all()
    assert np.isfinite(grid.resolution) and grid.resolution > 0 and np.isfinite(grid.origin).all()


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=10,
)


def mutated(base: dict[str, Any]) -> st.SearchStrategy[dict[str, Any]]:
    """base with some fields replaced by arbitrary values, some dropped, some added."""
    keys = list(base)
    return st.builds(
        lambda repl, drop, extra: {
            **{k: v for k, v in base.items() if k not in drop},
            **repl,
            **extra,
        },
        st.dictionaries(st.sampled_from(keys), values, max_size=3),
        st.sets(st.sampled_from(keys), max_size=2),
        st.dictionaries(st.one_of(st.text(max_size=6), st.integers(), st.booleans()), values, max_size=2),
    )


def yaml_text(docs: st.SearchStrategy[dict[str, Any]]) -> st.SearchStrategy[str]:
    return st.one_of(docs.map(lambda d: yaml.safe_dump(d, allow_unicode=True)), st.text(max_size=200))


# --------------------------------------------------------------------------- map_server

MAP_YAML = {"image": "m.png", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0}
MAP_YAML |= {"occupied_thresh": 0.65, "free_thresh": 0.25, "mode": "trinary"}


@st.composite
def images(draw: st.DrawFn) -> bytes:
    mode = draw(st.sampled_from(["L", "LA", "RGB", "RGBA", "P", "1", "I;16", "I", "F"]))
    w, h = draw(st.integers(1, 12)), draw(st.integers(1, 12))
    fmt = draw(st.sampled_from(["PNG", "PPM", "BMP", "TIFF"]))
    seed = draw(st.integers(0, 2**32 - 1))
    arr = np.random.default_rng(seed).integers(0, 256, (h, w), dtype=np.uint8)
    img = (
        Image.fromarray(arr, "L").convert(mode)
        if mode not in ("I;16", "I", "F")
        else Image.fromarray(arr).convert(mode)
    )
    buf = io.BytesIO()
    try:
        img.save(buf, format=fmt)
    except (OSError, ValueError, KeyError):
        img.convert("L").save(buf, format="PNG")
    data = buf.getvalue()
    cut = draw(st.one_of(st.none(), st.integers(0, len(data))))
    flip = draw(st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), max_size=3))
    raw = bytearray(data[:cut] if cut is not None else data)
    for i, b in flip:
        if i < len(raw):
            raw[i] = b
    return bytes(raw)


@FUZZ
@given(text=yaml_text(mutated(MAP_YAML)), image=st.one_of(images(), st.binary(max_size=300)))
def test_fuzz_map_server(text: str, image: bytes) -> None:
    with folder() as d:
        (d / "m.yaml").write_text(text)
        (d / "m.png").write_bytes(image)
        valid_or_navlearn_error(lambda: load_map(d / "m.yaml"), valid_grid, memory=True)


# --------------------------------------------------------------------------- MovingAI


@st.composite
def movingai_text(draw: st.DrawFn) -> str:
    h, w = draw(st.integers(-2, 8)), draw(st.integers(-2, 8))
    header = [f"type {draw(st.sampled_from(['octile', 'x']))}", f"height {h}", f"width {w}"]
    header = draw(st.permutations(header))
    header = [line for line in header if draw(st.booleans()) or True]
    rows = draw(st.lists(st.text(alphabet=".@GSTW \t", min_size=0, max_size=10), max_size=10))
    sep = draw(st.sampled_from(["map", "MAP", "", "map extra"]))
    return "\n".join([*header, sep, *rows]) + draw(st.sampled_from(["", "\n", "\n\n"]))


@FUZZ
@given(text=st.one_of(movingai_text(), st.text(max_size=200)))
def test_fuzz_movingai_map(text: str) -> None:
    with folder() as d:
        (d / "m.map").write_text(text)
        valid_or_navlearn_error(lambda: load_map(d / "m.map"), valid_grid, memory=True)


scen_field = st.one_of(st.integers(-5, 20).map(str), st.text(max_size=5), st.floats().map(str))


@FUZZ
@given(lines=st.lists(st.lists(scen_field, min_size=0, max_size=10).map("\t".join), max_size=5))
def test_fuzz_movingai_scen(lines: list[str]) -> None:
    with folder() as d:
        (d / "m.scen").write_text("version 1\n" + "\n".join(lines))

        def check(problems: list[Any]) -> None:
            for p in problems:
                assert 0 <= p.start_cell[0] < p.map_height and 0 <= p.start_cell[1] < p.map_width

        valid_or_navlearn_error(lambda: read_movingai_scenarios(d / "m.scen"), check)


# --------------------------------------------------------------------------- BARN .npy

dtypes = st.sampled_from(["<f8", "<f4", "<i8", "|u1", "|b1", "<c16", "|O", "<U3", "|V4", "<M8[s]", ">i4"])


@st.composite
def npy_bytes(draw: st.DrawFn) -> bytes:
    shape = tuple(draw(st.lists(st.integers(0, 10**6 if draw(st.booleans()) else 6), max_size=3)))
    header = {"descr": draw(dtypes), "fortran_order": draw(st.booleans()), "shape": shape}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    body = draw(st.one_of(st.binary(max_size=400), st.integers(0, 2).map(lambda v: bytes([v]) * 8 * 36)))
    return buf.getvalue() + body


@FUZZ
@given(data=st.one_of(npy_bytes(), st.binary(max_size=200)))
def test_fuzz_barn_npy(data: bytes) -> None:
    with folder() as d:
        (d / "m.npy").write_bytes(data)
        valid_or_navlearn_error(lambda: load_map(d / "m.npy"), valid_grid, memory=True)


# --------------------------------------------------------------------------- scenarios, robot and DWA YAML

SCENARIO = {"name": "x", "map": "m.npy", "start": [-4.0, 6.0, 0.0], "goal": [-3.0, 6.0]}
SCENARIO |= {"time_limit": 10.0, "robot": "turtlebot3_burger", "obstacles": [{"circle": [-3.5, 6.5, 0.1]}]}


@FUZZ
@given(text=yaml_text(mutated(SCENARIO)))
def test_fuzz_scenario_yaml(text: str) -> None:
    with folder() as d:
        np.save(d / "m.npy", np.zeros((12, 12), np.int8))
        (d / "s.yaml").write_text(text)

        def check(s: Scenario) -> None:
            assert isinstance(s, Scenario) and np.isfinite([*s.start, *s.goal, s.time_limit]).all()

        valid_or_navlearn_error(lambda: load_scenario(d / "s.yaml"), check)


@FUZZ
@given(cls=st.sampled_from([DWAConfig, RobotProfile]), data=st.data())
def test_fuzz_robot_and_dwa_yaml(cls: type, data: st.DataObject) -> None:
    import dataclasses

    base = dataclasses.asdict(cls())
    text = data.draw(yaml_text(mutated(base)))
    with folder() as d:
        (d / "c.yaml").write_text(text)

        def check(config: Any) -> None:
            assert isinstance(config, cls)
            for f in dataclasses.fields(config):
                v = getattr(config, f.name)
                assert not isinstance(v, float) or np.isfinite(v)

        valid_or_navlearn_error(lambda: load_yaml(cls, d / "c.yaml"), check)


# --------------------------------------------------------------------------- model files


def _neural_payload() -> bytes:
    from navlearn.planning.neural.model import ModelConfig, build_model, save_model

    config = ModelConfig(variant="fast", size=16, width=4, bottleneck=0)
    with folder() as d:
        return save_model(d / "m.pt", build_model(config), config).read_bytes()


NEURAL = _neural_payload()
tensors = st.builds(lambda n: torch.zeros(n), st.integers(0, 3))
plain = st.recursive(
    scalars | tensors,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)


@st.composite
def model_bytes(draw: st.DrawFn) -> bytes:
    kind = draw(st.sampled_from(["payload", "mutated", "truncated", "random"]))
    if kind == "random":
        return draw(st.binary(max_size=300))
    if kind == "truncated":
        return NEURAL[: draw(st.integers(0, len(NEURAL)))]
    if kind == "mutated":
        raw = bytearray(NEURAL)
        for i, b in draw(
            st.lists(st.tuples(st.integers(0, len(raw) - 1), st.integers(0, 255)), min_size=1, max_size=4)
        ):
            raw[i] = b
        return bytes(raw)
    payload = draw(mutated({"format": "navlearn-neural-global-v1", "model_config": {"variant": "fast", "size": 16}}))
    payload["state_dict"] = draw(plain)
    buf = io.BytesIO()
    torch.save(payload, buf)
    return buf.getvalue()


@FUZZ
@given(data=model_bytes())
def test_fuzz_model_files(data: bytes) -> None:
    from navlearn.control.learned.model import load_model as load_learned
    from navlearn.planning.neural.model import load_model as load_neural

    with folder() as d:
        (d / "m.pt").write_bytes(data)
        valid_or_navlearn_error(lambda: load_neural(d / "m.pt"), lambda r: r[0].eval())
        valid_or_navlearn_error(lambda: load_learned(d / "m.pt"), lambda r: r[0].eval())


# --------------------------------------------------------------------------- CARMEN logs

carmen_token = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(str), st.integers(-3, 400).map(str), st.text(max_size=4)
)


@st.composite
def carmen_line(draw: st.DrawFn) -> str:
    kind = draw(st.sampled_from(["FLASER", "ODOM", "PARAM", "", "#"]))
    n = draw(st.integers(0, 6))
    fields = [str(n), *[draw(carmen_token) for _ in range(n)]] if kind == "FLASER" else []
    fields += [draw(carmen_token) for _ in range(draw(st.integers(0, 11)))]
    return " ".join([kind, *fields])


@FUZZ
@given(lines=st.lists(carmen_line(), max_size=12), compressed=st.booleans())
def test_fuzz_carmen_logs(lines: list[str], compressed: bool) -> None:
    import gzip

    from navlearn.maps.carmen import CarmenLog, read_carmen_log

    def check(log: CarmenLog) -> None:
        assert log.ranges.ndim == 2 and not np.isnan(log.ranges).any() and (log.ranges > 0).all()
        assert np.isfinite(log.poses).all() and (np.diff(log.stamps) > 0).all()

    with folder() as d:
        text = "\n".join(lines).encode()
        (d / "l.log").write_bytes(gzip.compress(text) if compressed else text)
        valid_or_navlearn_error(lambda: read_carmen_log(d / "l.log"), check, memory=True)


# --------------------------------------------------------------------------- dataset folders


@pytest.fixture(scope="module")
def meta(expert: Path) -> dict[str, Any]:
    return json.loads((expert / "meta.json").read_text())


@FUZZ
@given(data=st.data())
def test_fuzz_dataset_folders(data: st.DataObject, expert: Path, meta: dict[str, Any]) -> None:
    from navlearn.planning.neural.dataset import ExpertSplit, load_split

    doc = data.draw(st.one_of(mutated(meta).map(json.dumps), values.map(json.dumps), st.text(max_size=50)))
    with folder() as d:
        shutil.copytree(expert, d / "data")
        (d / "data" / "meta.json").write_text(doc)
        valid_or_navlearn_error(lambda: load_split(d / "data", "train"), lambda s: isinstance(s, ExpertSplit))
