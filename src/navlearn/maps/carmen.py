"""CARMEN robot logs (text, optionally gzip): front laser scans with poses, and odometry.

Lines read: ``FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_timestamp hostname
logger_timestamp`` (ranges [m] over 180 degrees at `beam_angles`; the laser pose in the
corrected (map) frame, then the raw odometry pose) and ``ODOM x y theta tv rv
accel ipc_timestamp hostname logger_timestamp`` (tv [m/s], rv [rad/s]). Every other line type
(PARAM, SYNC, RLASER, TRUEPOS, NEFF, comments) is ignored.

Defined handling of imperfect data:
- a range that is NaN, <= 0, or >= `range_max` (a max-range reading: the SICK LMS reports
  81.83 m for no return) becomes inf, navlearn's "no return" (`control.base.Scan`); the count is
  kept in `CarmenLog.invalid_ranges` (max-range readings are not counted: they are normal);
- a FLASER line whose beam count differs from the log's first scan is skipped
  (`skipped["beam_count"]`), as is a scan whose timestamp is not after the previous kept scan's
  (`skipped["stamp_order"]`); ODOM lines out of time order are dropped the same way;
- a line of a known type whose fields do not parse (wrong field count, not numbers, a
  non-finite pose) is an error naming the line: the file is not a CARMEN log as written.
"""

from __future__ import annotations

import gzip
import io
import math
import os
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from navlearn import inputs
from navlearn.errors import MapFormatError, require_file
from navlearn.geometry import wrap_angle
from navlearn.maps.io import max_map_cells

MAX_BEAMS = 100_000
"""Most range values of one FLASER line."""
MAX_LINE_CHARS = 16 * MAX_BEAMS + 1024
"""Longest line read [characters]: a FLASER line of MAX_BEAMS values of up to 15 digits, its pose
and stamps (a line is read whole before it is split)."""
DEFAULT_RANGE_MAX = 80.0
"""Readings at or beyond this range [m] are max-range returns (no return)."""


def beam_angles(n: int) -> NDArray[np.float64]:
    """Beam angles (n,) [rad] of a CARMEN front laser of n beams over 180 degrees, relative to
    the heading: -pi/2 + pi i / n for n = 180 or 360 (1 or 0.5 degree apart, CARMEN's
    convention), -pi/2 + pi i / (n - 1) otherwise (181 or 361 beams: both ends included)."""
    step = math.pi / n if n in (180, 360) else math.pi / max(n - 1, 1)
    return -math.pi / 2 + step * np.arange(n, dtype=np.float64)


@dataclass(frozen=True)
class CarmenLog:
    """The scans (N of B beams) and odometry (M readings) of a CARMEN log, in time order."""

    ranges: NDArray[np.float64]
    """(N, B) [m]; inf: no return."""
    angles: NDArray[np.float64]
    """(B,) beam angles [rad] relative to the heading."""
    poses: NDArray[np.float64]
    """(N, 3) laser pose (x [m], y [m], theta [rad]) in the corrected frame."""
    odom_poses: NDArray[np.float64]
    """(N, 3) raw odometry pose at each scan."""
    stamps: NDArray[np.float64]
    """(N,) scan times (ipc_timestamp) [s]."""
    odom_times: NDArray[np.float64]
    """(M,) ODOM times [s]."""
    velocities: NDArray[np.float64]
    """(M, 2) ODOM (tv [m/s], rv [rad/s])."""
    range_max: float = DEFAULT_RANGE_MAX
    invalid_ranges: int = 0
    """Ranges that were NaN or <= 0 (now inf)."""
    skipped: dict[str, int] = field(default_factory=dict)
    """Lines skipped, by reason: "beam_count", "stamp_order", "odom_order"."""

    def velocity_at(self, t: float) -> NDArray[np.float64]:
        """(tv, rv) of the latest ODOM at or before t ((0, 0) before the first)."""
        i = int(np.searchsorted(self.odom_times, t, side="right")) - 1
        return self.velocities[i].copy() if i >= 0 else np.zeros(2)

    def scan_velocities(self) -> tuple[NDArray[np.float64], str]:
        """(N, 2) (tv [m/s], rv [rad/s]) at each scan, and where they come from: the latest
        ODOM's ("odom"), or, when the log's ODOM velocities are all zero (not recorded, as in
        the Intel lab log), the scans' odometry poses' change since the latest scan at least
        VELOCITY_WINDOW_S earlier ("poses": tv along the heading there, rv the wrapped heading
        change, each over the time between the two; (0, 0) before the first such scan)."""
        if np.any(self.velocities != 0.0):
            return np.array([self.velocity_at(float(t)) for t in self.stamps]).reshape(-1, 2), "odom"
        out = np.zeros((len(self.stamps), 2))
        earlier = np.searchsorted(self.stamps, self.stamps - VELOCITY_WINDOW_S, side="right") - 1
        for i, j in enumerate(earlier):
            if j < 0:
                continue
            dt = self.stamps[i] - self.stamps[j]  # >= VELOCITY_WINDOW_S: stamps increase strictly
            (dx, dy, dth), heading = self.odom_poses[i] - self.odom_poses[j], self.odom_poses[j, 2]
            out[i] = ((dx * np.cos(heading) + dy * np.sin(heading)) / dt, float(wrap_angle(dth)) / dt)
        return out, "poses"


VELOCITY_WINDOW_S = 0.5
"""Least time over which a velocity is taken from the scans' odometry poses where a log recorded
none [s] (the Intel log's kept scans are 3.4 s apart at the median, some 10 ms: over those a
pose's jitter read as 5 m/s)."""


def _numbers(parts: list[str], where: str) -> list[float]:
    try:
        return [float(p) for p in parts]
    except ValueError:
        raise MapFormatError(f"{where}: malformed numbers") from None


def read_carmen_log(path: str | os.PathLike[str], range_max: float = DEFAULT_RANGE_MAX) -> CarmenLog:
    """Read a CARMEN log (module docstring); gzip is recognised by its magic bytes. At most
    `max_map_cells()` range values are read (the memory limit of the map readers)."""
    path = Path(path)
    require_file(path, "log", MapFormatError)
    if not (math.isfinite(range_max) and range_max > 0):
        raise MapFormatError(f"range_max must be a positive number, got {range_max}")
    try:
        with inputs.open_regular(path) as fh:
            gz = fh.read(2) == b"\x1f\x8b"
    except OSError as exc:
        raise MapFormatError(f"{path}: cannot read the log ({exc.strerror})") from None
    scans: list[NDArray[np.float64]] = []
    odom: list[list[float]] = []
    skipped = {"beam_count": 0, "stamp_order": 0, "odom_order": 0}
    beams, limit = 0, max_map_cells()
    try:
        with (
            inputs.open_regular(path) as raw,
            io.TextIOWrapper(gzip.GzipFile(fileobj=raw) if gz else raw, "utf-8") as fh,
        ):
            for n, line in enumerate(iter(partial(fh.readline, MAX_LINE_CHARS), ""), start=1):
                if len(line) == MAX_LINE_CHARS and not line.endswith("\n"):
                    raise MapFormatError(f"{path}: line {n} is longer than {MAX_LINE_CHARS} characters")
                parts = line.split()
                if not parts or parts[0] not in ("FLASER", "ODOM"):
                    continue
                where = f"{path}: line {n} ({parts[0]})"
                if parts[0] == "ODOM":
                    if len(parts) != 10:
                        raise MapFormatError(f"{where}: expected 10 fields, got {len(parts)}")
                    values = _numbers(parts[1:8], where)
                    if not all(math.isfinite(v) for v in values):
                        raise MapFormatError(f"{where}: non-finite odometry")
                    if odom and not values[6] > odom[-1][6]:
                        skipped["odom_order"] += 1
                        continue
                    odom.append(values)
                    continue
                count = _numbers(parts[1:2], where)[0]
                if not 1 <= count <= MAX_BEAMS or count != int(count) or len(parts) != int(count) + 11:
                    raise MapFormatError(f"{where}: expected {parts[1]} ranges and 9 more fields, got {len(parts)}")
                values = _numbers(parts[2 : int(count) + 9], where)
                if not all(math.isfinite(v) for v in values[int(count) :]):
                    raise MapFormatError(f"{where}: non-finite pose or timestamp")
                beams = beams or int(count)
                if int(count) != beams:
                    skipped["beam_count"] += 1
                    continue
                if scans and not values[-1] > scans[-1][-1]:
                    skipped["stamp_order"] += 1
                    continue
                if (len(scans) + 1) * beams > limit:
                    raise MapFormatError(f"{path}: more than {limit} range values (NAVLEARN_MAX_MAP_CELLS)")
                scans.append(np.array(values))  # 8 bytes a value, not a Python float's 32
    except (OSError, EOFError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"{path}: cannot read the log ({exc})") from None
    if not scans:
        raise MapFormatError(f"{path}: no FLASER lines; not a CARMEN log with laser scans")
    table = np.stack(scans)
    ranges = table[:, :beams]
    invalid = ~(ranges > 0)  # NaN and <= 0
    ranges = np.where(invalid | (ranges >= range_max), np.inf, ranges)
    odom_table = np.array(odom, dtype=np.float64).reshape(-1, 7)
    return CarmenLog(
        ranges=ranges,
        angles=beam_angles(beams),
        poses=table[:, beams : beams + 3],
        odom_poses=table[:, beams + 3 : beams + 6],
        stamps=table[:, beams + 6],
        odom_times=odom_table[:, 6],
        velocities=odom_table[:, 3:5],
        range_max=float(range_max),
        invalid_ranges=int(invalid.sum()),
        skipped=skipped,
    )
