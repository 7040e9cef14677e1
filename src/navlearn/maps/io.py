"""Map readers and writers: ROS map_server (yaml + pgm/png), MovingAI (.map, .scen), BARN (.npy).

Every reader returns a `GridMap` whose row 0 is the map's bottom edge (world y up). Images and
MovingAI text store the top row first, so both are flipped on load and on save.

map_server semantics follow Nav2's ``map_io``: shade = mean of the colour channels / 255 (16-bit
images: / 65535), in ``trinary`` mode with the alpha (opacity) averaged in as a fourth channel
(R, G, B, A; a grey-alpha pixel counts its grey three times), as Nav2 and ROS 1's map_server do;
p = shade when ``negate`` else 1 - shade; p > occupied_thresh -> 100, p < free_thresh -> 0, else
unknown (-1) in ``trinary`` mode, ``rint(100 * (p - free) / (occ - free))`` in ``scale`` mode
(where any pixel with alpha < 255 is unknown, checked first as Nav2 does), and the pixel value
itself in ``raw`` mode (values above 100 -> -1). The fields map_server requires are required
(`REQUIRED_HINT`); ``mode`` defaults to trinary and other keys are ignored, as there.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image, UnidentifiedImageError

from navlearn import inputs
from navlearn.atomic import atomic_path
from navlearn.config import dump_yaml, read_yaml
from navlearn.errors import MapFormatError, first_line, require_file
from navlearn.maps.grid import FREE, MAX_ORIGIN_M, MAX_RESOLUTION, MIN_RESOLUTION, OCCUPIED, UNKNOWN, GridMap
from navlearn.paths import check_output

MAP_SERVER_MODES = ("trinary", "scale", "raw")
REQUIRED_HINT = (
    "map_server needs image, resolution, origin, negate, occupied_thresh and free_thresh; "
    "map_saver writes negate: 0, occupied_thresh: 0.65 and free_thresh 0.196 (ROS 1) or 0.25 (Nav2)"
)
"""Nav2's and ROS 1's map_server refuse a map YAML without these fields; only ``mode`` has a
default (trinary). Required here too, so that a misspelt threshold is not silently a default."""
CONVERTED_MODES = {"1": "L", "P": "RGB", "PA": "RGBA", "CMYK": "RGB", "YCbCr": "RGB", "LAB": "RGB", "HSV": "RGB"}
"""PIL modes read as the shades they show (Nav2 reads pixels as colours, not palette indices); a
palette image has an alpha channel only with transparency (GraphicsMagick's matte: a PNG's tRNS
chunk), as a grey or RGB one with a tRNS colour (`_transparent`)."""
UNKNOWN_SHADE_P = 1.0 - 205 / 255
"""Occupancy probability map_server reads from the trinary unknown pixel 205 (not negated)."""
MOVINGAI_PASSABLE = frozenset(".GS")
BARN_RESOLUTION = 0.15
DEFAULT_MAX_MAP_CELLS = 50_000_000
"""Largest map read by default [cells] (e.g. 7000 x 7000; a costmap of it needs a few GB);
the environment variable NAVLEARN_MAX_MAP_CELLS sets another limit."""
#: World position of the lower-left corner of BARN cell (row 0, col 0); see tests/data/external/README.md.
BARN_ORIGIN = (-4.425 - BARN_RESOLUTION / 2, 5.175 - BARN_RESOLUTION / 2, 0.0)


MAX_SCEN_BYTES = 64 << 20
"""Most bytes of a MovingAI .scen file [bytes] (the benchmark's largest are about 1 MB)."""


def max_map_cells() -> int:
    """The map size limit [cells]: NAVLEARN_MAX_MAP_CELLS, else DEFAULT_MAX_MAP_CELLS."""
    text = os.environ.get("NAVLEARN_MAX_MAP_CELLS", "")
    if not text:
        return DEFAULT_MAX_MAP_CELLS
    try:
        limit = int(text)
    except ValueError:
        limit = 0
    if limit < 1:
        raise MapFormatError(f"NAVLEARN_MAX_MAP_CELLS must be a positive integer, got {text!r}")
    return limit


def check_map_size(rows: int, cols: int, source: Path | str) -> None:
    """MapFormatError if a rows x cols map declared by `source` has no cells or is over
    `max_map_cells()`, checked before anything of that size is allocated."""
    if rows <= 0 or cols <= 0:
        raise MapFormatError(f"{source}: a {rows} x {cols} map has no cells")
    limit = max_map_cells()
    if rows * cols > limit:
        raise MapFormatError(
            f"{source}: a {rows} x {cols} map ({rows * cols} cells) is over the limit of {limit} cells "
            "(set NAVLEARN_MAX_MAP_CELLS to allow it)"
        )


def load_map(path: str | os.PathLike[str], **kwargs: Any) -> GridMap:
    """Load any supported map, choosing the reader from the file extension:
    ``.yaml``/``.yml`` map_server, ``.map`` MovingAI, ``.npy`` BARN grid."""
    path = Path(path)
    require_file(path, "map", MapFormatError)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return read_map_server(path)
    if suffix == ".map":
        return read_movingai_map(path, **kwargs)
    if suffix == ".npy":
        return read_barn_grid(path)
    if suffix in (".pgm", ".png"):
        raise MapFormatError(f"{path}: an image alone has no resolution or origin; load its map_server .yaml")
    raise MapFormatError(f"{path}: unknown map format {suffix!r} (expected .yaml, .map or .npy)")


# --------------------------------------------------------------------------- map_server


def _field(meta: dict[str, Any], key: str, path: Path, default: Any = None) -> Any:
    if key not in meta:
        if default is None:
            raise MapFormatError(f"{path}: missing required field {key!r} ({REQUIRED_HINT})")
        return default
    return meta[key]


def _number(value: Any, key: str, path: Path) -> float:
    if isinstance(value, bool):  # YAML's true is no scale
        raise MapFormatError(f"{path}: field {key!r} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise MapFormatError(f"{path}: field {key!r} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise MapFormatError(f"{path}: field {key!r} must be finite, got {value!r}")
    return out


def read_map_server(path: str | os.PathLike[str]) -> GridMap:
    """Read a ROS map_server map: the yaml and the image it names (relative to the yaml)."""
    path = Path(path)
    require_file(path, "map", MapFormatError)
    meta = read_yaml(path, MapFormatError)
    if not isinstance(meta, dict):
        raise MapFormatError(f"{path}: expected a YAML mapping with image, resolution and origin")
    name = _field(meta, "image", path)
    if not isinstance(name, str) or not name.strip():
        raise MapFormatError(f"{path}: field 'image' must name the image file, got {name!r}")
    image = Path(name)
    if not image.is_absolute():
        image = path.parent / image
    resolution = _number(_field(meta, "resolution", path), "resolution", path)
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        raise MapFormatError(
            f"{path}: field 'resolution' must be in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] [m], got {resolution}"
        )
    origin = _field(meta, "origin", path)
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise MapFormatError(f"{path}: field 'origin' must be [x, y, yaw], got {origin!r}")
    origin_xyz = tuple(_number(v, "origin", path) for v in origin)
    if max(abs(origin_xyz[0]), abs(origin_xyz[1])) > MAX_ORIGIN_M:
        raise MapFormatError(f"{path}: field 'origin' must have |x|, |y| <= {MAX_ORIGIN_M:g} [m], got {origin!r}")
    negate = _field(meta, "negate", path)
    if negate not in (0, 1, True, False):
        raise MapFormatError(f"{path}: field 'negate' must be 0 or 1, got {negate!r}")
    occ_th = _number(_field(meta, "occupied_thresh", path), "occupied_thresh", path)
    free_th = _number(_field(meta, "free_thresh", path), "free_thresh", path)
    if not 0.0 <= free_th < occ_th <= 1.0:
        raise MapFormatError(f"{path}: need 0 <= free_thresh < occupied_thresh <= 1, got {free_th}, {occ_th}")
    mode = str(_field(meta, "mode", path, "trinary")).lower()
    if mode not in MAP_SERVER_MODES:
        raise MapFormatError(f"{path}: field 'mode' must be one of {MAP_SERVER_MODES}, got {mode!r}")
    pixels, alpha = _read_image(image, path)
    data = occupancy_from_pixels(pixels, alpha, mode, bool(negate), occ_th, free_th, image)
    return GridMap(np.flipud(data), resolution, origin_xyz, name=path.stem)  # type: ignore[arg-type]


def _read_image(image: Path, yaml_path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Image -> (mean of colour channels [0, 255], alpha [0, 255] or None), top row first."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # PIL's size, EXIF and palette warnings: the checks here decide
            with inputs.open_regular(image) as fh, Image.open(fh) as img:
                check_map_size(img.size[1], img.size[0], image)
                img.load()
                transparent = img.info.get("transparency")
                if img.mode == "P" and transparent is not None:  # a palette with a transparent entry
                    img, transparent = img.convert("RGBA"), None
                elif img.mode in CONVERTED_MODES:  # palette indices or 1-bit values are not shades
                    img, transparent = img.convert(CONVERTED_MODES[img.mode]), None
                arr = np.asarray(img)
                mode = img.mode
                if mode == "I" and img.format == "PPM":  # a 16-bit PGM: PIL gives its values scaled to 0..65535
                    mode = "I;16"
    except FileNotFoundError:
        raise MapFormatError(f"{yaml_path}: image file not found: {image}") from None
    except Image.DecompressionBombError:
        raise MapFormatError(
            f"{yaml_path}: image {image} declares more pixels than PIL opens (the map limit is "
            f"{max_map_cells()} cells; NAVLEARN_MAX_MAP_CELLS)"
        ) from None
    except UnidentifiedImageError:  # PIL's words name its file handle, not the file
        raise MapFormatError(f"{yaml_path}: cannot read image {image} (not an image format PIL reads)") from None
    except (OSError, ValueError, SyntaxError) as exc:
        detail = first_line(exc)
        raise MapFormatError(f"{yaml_path}: cannot read image {image} ({detail})") from None
    if mode in ("I", "F"):
        raise MapFormatError(f"{image}: 32-bit images are not map_server maps (use 8 or 16 bits)")
    alpha = _transparent(arr, transparent) if mode in ("L", "RGB") or mode.startswith("I;16") else None
    if mode.startswith("I;16"):  # 16-bit grey: shades as Nav2's GraphicsMagick scales them
        return arr.astype(np.float64) * (255.0 / 65535.0), alpha
    if arr.ndim == 2:
        return arr.astype(np.float64), alpha
    if alpha is not None:  # RGB with a tRNS colour
        return arr.mean(axis=2, dtype=np.float64), alpha
    has_alpha = mode in ("RGBA", "LA")
    colour = arr[..., :-1] if has_alpha else arr  # averaged without a float copy of every channel
    return colour.mean(axis=2, dtype=np.float64), (arr[..., -1].astype(np.float64) if has_alpha else None)


def _transparent(arr: NDArray[Any], colour: object) -> NDArray[np.float64] | None:
    """The alpha [0, 255] a PNG's tRNS chunk gives a grey or RGB image (0 where a pixel is the
    transparent grey or colour `colour`, 255 elsewhere), or None without one."""
    if colour is None:
        return None
    if arr.ndim == 3:
        hit = np.all(arr[..., :3] == np.asarray(colour).reshape(-1)[:3], axis=2)
    else:
        hit = arr == np.asarray(colour).reshape(-1)[0]
    return np.where(hit, 0.0, 255.0)


def occupancy_from_pixels(
    pixels: NDArray[np.float64],
    alpha: NDArray[np.float64] | None,
    mode: str,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    source: Path | str = "image",
) -> NDArray[np.int8]:
    """map_server pixel interpretation (module docstring); rows stay in image order."""
    if mode == "raw":
        raw = np.rint(pixels).astype(np.int16)
        return np.where(raw > OCCUPIED, UNKNOWN, raw).astype(np.int8)
    if mode == "trinary" and alpha is not None:
        pixels = (3.0 * pixels + alpha) / 4.0
    shade = pixels / 255.0
    p = shade if negate else 1.0 - shade
    if mode == "trinary":
        middle = np.full(p.shape, UNKNOWN, np.int16)
    else:
        middle = np.rint(100.0 * (p - free_thresh) / (occupied_thresh - free_thresh)).astype(np.int16)
    data = np.where(p > occupied_thresh, OCCUPIED, np.where(p < free_thresh, FREE, middle))
    if mode == "scale" and alpha is not None:
        data[alpha < 255] = UNKNOWN
    return data.astype(np.int8)


def write_map_server(
    grid: GridMap,
    yaml_path: str | os.PathLike[str],
    mode: str = "trinary",
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    overwrite: bool = True,
) -> Path:
    """Write `grid` as map_server yaml + pgm (beside the yaml, same stem), as Nav2's map_saver does;
    InputError before writing anything if either file exists and not `overwrite`.

    trinary: free 254, occupied 0, unknown 205 (pgm); scale: 255 - round(2.55 * value) in a
    grey + alpha png whose unknown cells are transparent (map_server reads alpha < 255 as unknown
    in scale mode; a grey 205 would read back as free); raw: the values themselves, unknown 255
    (pgm). Both files are written atomically. In trinary, values up to round(100 free_thresh) are
    free and from round(100 occupied_thresh) occupied, as Nav2's map_saver has it; thresholds under
    which 205 would not read back as unknown (p = 50 / 255 = 0.196 must lie within [free_thresh,
    occupied_thresh]: Nav2's default free_thresh 0.25 reads it as free) are refused for a grid with
    unknown cells. In scale mode values 1..99 come back rounded through the thresholds (as with Nav2).
    """
    if mode not in MAP_SERVER_MODES:
        raise MapFormatError(f"mode must be one of {MAP_SERVER_MODES}, got {mode!r}")
    yaml_path = Path(yaml_path)
    data = np.flipud(grid.data).astype(np.int16)
    unknown = data < 0
    if mode == "trinary":
        if unknown.any() and not free_thresh <= UNKNOWN_SHADE_P <= occupied_thresh:
            raise MapFormatError(
                f"free_thresh {free_thresh:g} and occupied_thresh {occupied_thresh:g} would read this map's unknown "
                f"cells (205) back as {'free' if free_thresh > UNKNOWN_SHADE_P else 'occupied'}: the unknown "
                f"shade's p = {UNKNOWN_SHADE_P:.4f} must lie between them (ROS map_saver's free_thresh is 0.196)"
            )
        pixels = np.full(data.shape, 205, np.int16)
        pixels[data <= round(OCCUPIED * free_thresh)] = 254
        pixels[data >= round(OCCUPIED * occupied_thresh)] = 0
        pixels[unknown] = 205
    elif mode == "scale":
        pixels = 255 - np.rint(2.55 * np.clip(data, 0, 100)).astype(np.int16)
    else:
        pixels = np.where(unknown, 255, data)
    image_path = yaml_path.with_suffix(".png" if mode == "scale" else ".pgm")
    check_output(yaml_path, overwrite)
    check_output(image_path, overwrite)
    meta = {
        "image": image_path.name,
        "mode": mode,
        "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin],
        "negate": 0,
        "occupied_thresh": occupied_thresh,
        "free_thresh": free_thresh,
    }
    with atomic_path(image_path) as tmp:
        if mode == "scale":
            alpha = np.where(unknown, 0, 255).astype(np.uint8)
            Image.fromarray(np.stack([pixels.astype(np.uint8), alpha], axis=2), mode="LA").save(tmp, format="PNG")
        else:
            Image.fromarray(pixels.astype(np.uint8), mode="L").save(tmp, format="PPM")
    with atomic_path(yaml_path) as tmp:
        tmp.write_text(dump_yaml(meta))
    return yaml_path


# --------------------------------------------------------------------------- MovingAI


@dataclass(frozen=True)
class MovingAIProblem:
    """One line of a MovingAI .scen file; cells are (row, col) into `load_map(...).data`."""

    bucket: int
    map_name: str
    map_width: int
    map_height: int
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    optimal_length: float


def read_movingai_map(path: str | os.PathLike[str], resolution: float = 1.0) -> GridMap:
    """Read a MovingAI .map; '.', 'G', 'S' are free, every other character occupied.

    MovingAI maps carry no scale: `resolution` [m/cell] defaults to 1. The first text row is the
    top of the map (row height-1 of the grid).
    """
    path = Path(path)
    try:  # one character per cell and a newline per row at most, and a header
        lines = inputs.read_text(path, 2 * max_map_cells() + inputs.MAX_TEXT_BYTES).splitlines()
    except FileNotFoundError:
        raise MapFormatError(f"map file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"{path}: cannot read MovingAI map ({exc})") from None
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        elif parts:
            raise MapFormatError(f"{path}: line {i + 1}: malformed header line {lines[i]!r}")
        i += 1
    if i == len(lines):
        raise MapFormatError(f"{path}: no 'map' line; not a MovingAI .map file")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        got = {k: header.get(k, "missing")[:20] for k in ("height", "width")}  # a 5000-digit value is not echoed whole
        raise MapFormatError(f"{path}: header needs integer 'height' and 'width', got {got}") from None
    if height < 1 or width < 1:
        raise MapFormatError(f"{path}: header 'height' and 'width' must be >= 1, got {height} and {width}")
    check_map_size(height, width, path)
    body = lines[i + 1 :]
    while body and not body[-1].strip():
        body.pop()  # trailing blank lines
    if len(body) != height:
        raise MapFormatError(f"{path}: expected {height} rows (the header's height) but the map has {len(body)}")
    rows = [line.rstrip("\r\n") for line in body]
    if any(len(r) != width for r in rows):
        bad = next(k for k, r in enumerate(rows) if len(r) != width)
        raise MapFormatError(f"{path}: expected {height} rows of {width} characters; map row {bad} differs")
    chars = np.array([list(r) for r in rows])
    free = np.isin(chars, list(MOVINGAI_PASSABLE))
    data = np.where(free, FREE, OCCUPIED).astype(np.int8)
    return GridMap(np.flipud(data), resolution, (0.0, 0.0, 0.0), name=path.stem)


def write_movingai_map(grid: GridMap, path: str | os.PathLike[str]) -> Path:
    """Write `grid` as a MovingAI octile .map: free '.', occupied and unknown '@'."""
    path = Path(path)
    rows = np.flipud(np.where(grid.free, ".", "@"))
    text = f"type octile\nheight {grid.shape[0]}\nwidth {grid.shape[1]}\nmap\n"
    text += "\n".join("".join(r) for r in rows) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return path


def read_movingai_scenarios(path: str | os.PathLike[str], grid: GridMap | None = None) -> list[MovingAIProblem]:
    """Read a MovingAI .scen (version 1): x is the column, y the row counted from the top line.
    With `grid` (the map the problems are for), a problem whose map size differs from the grid's
    is a MapFormatError: its cells would fall on other rows without a word."""
    path = Path(path)
    try:
        lines = inputs.read_text(path, MAX_SCEN_BYTES).splitlines()
    except FileNotFoundError:
        raise MapFormatError(f"scenario file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"{path}: cannot read scenario file ({exc})") from None
    problems = []
    for n, line in enumerate(lines, start=1):
        parts = line.split("\t") if "\t" in line else line.split()
        if not parts or parts[0].lower() == "version" or not line.strip():
            continue
        if len(parts) != 9:
            raise MapFormatError(f"{path}: line {n}: expected 9 fields, got {len(parts)}")
        try:
            bucket, width, height, sx, sy, gx, gy = (int(parts[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            optimal = float(parts[8])
        except ValueError:
            raise MapFormatError(f"{path}: line {n}: malformed numbers in {line!r}") from None
        for x, y in ((sx, sy), (gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise MapFormatError(f"{path}: line {n}: cell ({x}, {y}) outside the {width}x{height} map")
        if grid is not None and (height, width) != grid.shape:
            raise MapFormatError(
                f"{path}: line {n}: a problem of a {width}x{height} map ({parts[1]}), not of {grid.name}'s "
                f"{grid.shape[1]}x{grid.shape[0]}"
            )
        problems.append(
            MovingAIProblem(bucket, parts[1], width, height, (height - 1 - sy, sx), (height - 1 - gy, gx), optimal)
        )
    return problems


# --------------------------------------------------------------------------- BARN


def read_barn_grid(path: str | os.PathLike[str]) -> GridMap:
    """Read a BARN grid (.npy, 1 = obstacle) in BARN's world frame.

    BARN indexes its grid [r, c] with r along world x and c along world y, so the GridMap's data
    is the transpose (row = c along y, col = r along x), at 0.15 m per cell.
    """
    path = Path(path)
    require_file(path, "map", MapFormatError)
    shape, data_bytes = _npy_header(path, "a BARN grid")
    if len(shape) != 2:
        raise MapFormatError(f"{path}: a BARN grid is a 2D array of 0 and 1, got shape {shape}")
    check_map_size(shape[0], shape[1], path)
    raw = _npy_load(path, data_bytes)
    if raw.ndim != 2 or not np.isin(raw, (0, 1)).all():
        raise MapFormatError(f"{path}: a BARN grid is a 2D array of 0 and 1, got {raw.dtype} {raw.shape}")
    data = np.where(raw.T == 1, OCCUPIED, FREE).astype(np.int8)
    return GridMap(data, BARN_RESOLUTION, BARN_ORIGIN, name=path.stem)


def read_barn_path(path: str | os.PathLike[str], grid_shape: tuple[int, ...] | None = None) -> NDArray[np.int64]:
    """Read a BARN reference path (N, 2) of BARN (r, c) cells as (row, col) cells of `read_barn_grid`:
    whole numbers, each (with `grid_shape`, the BARN grid file's (rows, cols)) a cell of its grid."""
    path = Path(path)
    shape, data_bytes = _npy_header(path, "a BARN path")
    if len(shape) != 2 or shape[1] != 2 or shape[0] < 1:
        raise MapFormatError(f"{path}: a BARN path is an (N, 2) array with N >= 1, got {shape}")
    check_map_size(shape[0], 2, path)
    raw = _npy_load(path, data_bytes)
    if raw.ndim != 2 or raw.shape[1] != 2:
        raise MapFormatError(f"{path}: a BARN path is an (N, 2) array, got {raw.shape}")
    with np.errstate(invalid="ignore"):
        whole = np.isfinite(raw).all() and (raw == np.round(raw)).all()
    if not whole:
        raise MapFormatError(f"{path}: a BARN path holds whole cell indices, got non-integer or non-finite values")
    cells = np.ascontiguousarray(raw[:, ::-1]).astype(np.int64)
    if grid_shape is not None and ((cells < 0).any() or (cells >= np.asarray(grid_shape[:2])).any()):
        raise MapFormatError(f"{path}: a BARN path's cells must lie in its {grid_shape[0]} x {grid_shape[1]} grid")
    return cells


def barn_grid_shape(path: str | os.PathLike[str]) -> tuple[int, ...]:
    """The (rows, cols) a BARN grid file declares, read from its header only."""
    return _npy_header(Path(path), "a BARN grid")[0]


def _npy_header(path: Path, what: str) -> tuple[tuple[int, ...], tuple[int, int]]:
    """(shape, (bytes declared, bytes present)) of a .npy file, read before any array is
    allocated; MapFormatError unless it holds booleans, integers or real floats (no objects, no
    complex numbers)."""
    try:
        with inputs.open_regular(path) as fh:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                raise ValueError(f"unsupported .npy version {version}")
            data_bytes = os.fstat(fh.fileno()).st_size - fh.tell()
    except FileNotFoundError:
        raise MapFormatError(f"map file not found: {path}") from None
    except (OSError, ValueError, SyntaxError, TypeError) as exc:
        detail = first_line(exc)
        raise MapFormatError(f"{path}: not a readable .npy array ({detail})") from None
    if dtype.kind not in "biuf":
        raise MapFormatError(f"{path}: {what} must hold booleans, integers or real floats, got dtype {dtype}")
    shape = tuple(int(n) for n in shape)
    return shape, (math.prod(shape) * dtype.itemsize, data_bytes)


def _npy_load(path: Path, data_bytes: tuple[int, int]) -> NDArray[Any]:
    """np.load without pickles, once the data present covers the size declared (np.load would
    allocate that first); MapFormatError if it does not match its header."""
    declared, present = data_bytes
    if present < declared:
        raise MapFormatError(f"{path}: the header declares {declared} bytes of data but {present} follow")
    try:
        return np.asarray(np.load(path, allow_pickle=False))
    except (OSError, ValueError, EOFError) as exc:
        detail = first_line(exc)
        raise MapFormatError(f"{path}: not a readable .npy array ({detail})") from None


# --------------------------------------------------------------------------- shipped maps

BUILTIN_MAPS = ("turtlebot3_world", "office_open", "office_cluttered")


def builtin_map_path(name: str) -> Path:
    """Path of a map shipped inside the package (see navlearn/data/maps/README.md)."""
    if name not in BUILTIN_MAPS:
        raise MapFormatError(f"unknown built-in map {name!r}; built-in maps: {', '.join(BUILTIN_MAPS)}")
    from importlib.resources import files

    return Path(str(files("navlearn") / "data" / "maps" / f"{name}.yaml"))


def map_path(spec: str | os.PathLike[str]) -> Path:
    """The file a map spec names: a file path, or a built-in map's name (e.g. "turtlebot3_world")
    when no such file exists."""
    text = str(spec)
    return builtin_map_path(text) if text in BUILTIN_MAPS and not Path(text).exists() else Path(spec)


def resolve_map(spec: str | os.PathLike[str]) -> GridMap:
    """Load a map from a file path, or a built-in map by name (`map_path`); a name that is
    neither is named with the built-in maps."""
    path = map_path(spec)
    if not path.suffix and not path.exists():  # no file, no extension: meant as a built-in name
        raise MapFormatError(f"no map file or built-in map {str(spec)!r}; built-in maps: {', '.join(BUILTIN_MAPS)}")
    return load_map(path)
