"""CARMEN robot logs (text, optionally gzip): front laser scans with poses, and odometry.

Lines read: ``FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_timestamp hostname
logger_timestamp`` (ranges [m] over 180 degrees at `beam_angles`; the laser pose in the
corrected (map) frame, then the raw odometry pose); in a log without FLASER lines, CARMEN 0.7's
``ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
remission_mode n r_1 .. r_n m e_1 .. e_m laser_x laser_y laser_theta robot_x robot_y robot_theta
tv rv forward_safety side_safety turn_axis ipc_timestamp hostname logger_timestamp`` (beam i at
start_angle + i angular_resolution [rad], readings at maximum_range [m] no return; the laser's
pose and the robot's, whose offset is `CarmenLog.laser_offset`: a laser mounted off the robot's
axis is refused); and ``ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp`` (tv
[m/s], rv [rad/s]). Every other line type (SYNC, RLASER, RAWLASER, TRUEPOS, NEFF, comments) is
ignored, and of the PARAM lines all but ``robot_frontlaser_offset`` (the laser's distance ahead
of the robot's centre, `CarmenLog.laser_offset`, for FLASER logs).

Defined handling of imperfect data:
- a range that is NaN, <= 0, or >= `range_max` (a max-range reading: the SICK LMS reports
  81.83 m for no return) becomes inf, navlearn's "no return" (`control.base.Scan`); the count is
  kept in `CarmenLog.invalid_ranges` (max-range readings are not counted: they are normal);
- a scan line whose beam count (for ROBOTLASER1: or angles or maximum range) differs from the
  log's most common one is skipped (`skipped["beam_count"]`); of the rest, the scans kept are the
  largest set whose timestamps increase in file order (`in_time_order`: a glitched stamp drops
  only itself; `skipped["stamp_order"]`), and a log that would lose more than `MAX_OUT_OF_ORDER`
  of its scans so (a clock reset, two logs joined) is refused, naming the line where time goes
  back; ODOM lines likewise (`skipped["odom_order"]`; the Intel log's ODOM is a quarter out of
  order);
- a last line cut short (no newline, its fields incomplete) or a gzip file cut short ends the
  log there (`skipped["truncated_end"]`), as a logger stopped mid-write leaves it;
- any other line of a known type whose fields do not parse (wrong field count, not numbers, a
  non-finite pose) is an error naming the line: the file is not a CARMEN log as written (a
  ROBOTLASER1 line only in a log without FLASER lines: a FLASER log's are not read).
"""

from __future__ import annotations

import bisect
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
"""Most range values of one FLASER line (ranges and remissions of a ROBOTLASER1 line)."""
MAX_LINE_CHARS = 16 * MAX_BEAMS + 1024
"""Longest line read [characters]: a FLASER line of MAX_BEAMS values of up to 15 digits, its pose
and stamps (a line is read whole before it is split)."""
MAX_LASER_OFFSET_M = 2.0
"""Largest front-laser offset read [m] (a robot's laser sits within its footprint)."""
MAX_OUT_OF_ORDER = 0.1
"""Largest share of a log's scans dropped for their time order before the log is refused."""
DEFAULT_RANGE_MAX = 80.0
"""Readings at or beyond this range [m] are max-range returns (no return)."""
MAX_MOUNT_ERROR = (0.01, math.radians(1.0))
"""Largest sideways offset [m] and yaw [rad] of a ROBOTLASER1 log's laser on its robot: the
replay models a laser on the robot's axis, facing forward (`CarmenLog.laser_offset`)."""
SCAN_TYPES = ("FLASER", "ROBOTLASER1")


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
    """Lines skipped, by reason: "beam_count", "stamp_order", "odom_order", "truncated_end"."""
    laser_offset: float = 0.0
    """How far forward of the robot's centre the front laser sits [m] (FLASER: PARAM
    robot_frontlaser_offset, 0 without it; ROBOTLASER1: the median over the scans of the laser's
    pose on the robot's): `poses` are the laser's."""
    scan_type: str = "FLASER"
    """The lines the scans came from (`SCAN_TYPES`)."""

    def robot_poses(self) -> NDArray[np.float64]:
        """(N, 3) the robot's centre at each scan: the laser pose moved back by `laser_offset`."""
        back = self.laser_offset * np.stack([np.cos(self.poses[:, 2]), np.sin(self.poses[:, 2])], axis=1)
        return np.column_stack([self.poses[:, :2] - back, self.poses[:, 2]])

    def robot_scan(self, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(ranges, angles) (B,) of scan i seen from the robot's centre (with `laser_offset` 0,
        the scan as logged); a beam without a return keeps its angle."""
        r, a = self.ranges[i], self.angles
        if self.laser_offset == 0.0:
            return r.copy(), a.copy()
        hit = np.isfinite(r)
        x, y = self.laser_offset + np.where(hit, r, 1.0) * np.cos(a), np.where(hit, r, 1.0) * np.sin(a)
        return np.where(hit, np.hypot(x, y), np.inf), np.where(hit, np.arctan2(y, x), a)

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


def _parse_line(line: str, where: str) -> tuple[str, tuple[float, ...], NDArray[np.float64]] | None:
    """An ODOM line's 7 numbers (x .. ipc_timestamp), or a scan line's ranges, its two poses
    (the laser's, then FLASER's odometry or ROBOTLASER1's robot pose) and ipc_timestamp, with
    its type and beam geometry (FLASER: (n,); ROBOTLASER1: (n, start_angle, angular_resolution,
    maximum_range)); None for any other line; MapFormatError naming `where` for a line of these
    types whose fields do not parse."""
    parts = line.split()
    if not parts or parts[0] not in ("ODOM", *SCAN_TYPES):
        return None
    where = f"{where} ({parts[0]})"
    if parts[0] == "ODOM":
        if len(parts) != 10:
            raise MapFormatError(f"{where}: expected 10 fields, got {len(parts)}")
        values = _numbers(parts[1:8], where)
        if not all(math.isfinite(v) for v in values):
            raise MapFormatError(f"{where}: non-finite odometry")
        return "ODOM", (), np.array(values)
    if parts[0] == "ROBOTLASER1":
        return _robot_laser(parts, where)
    count = _count(parts[1:2], where, "beam", 1, MAX_BEAMS)
    if len(parts) != count + 11:
        raise MapFormatError(f"{where}: expected {count} ranges and 9 more fields, got {len(parts)} fields")
    values = _numbers(parts[2 : count + 9], where)
    if not all(math.isfinite(v) for v in values[count:]):
        raise MapFormatError(f"{where}: non-finite pose or timestamp")
    return "FLASER", (count,), np.array(values)  # 8 bytes a value, not a Python float's 32


def _count(field: list[str], where: str, what: str, low: int, high: int) -> int:
    """The count in `field` (one item), or MapFormatError naming `where` unless it is an integer
    low..high."""
    value = _numbers(field, where)
    if len(value) != 1 or not low <= value[0] <= high or value[0] != int(value[0]):
        got = f", got {field[0]}" if field else ""
        raise MapFormatError(f"{where}: the {what} count must be an integer {low}..{high}{got}")
    return int(value[0])


def _robot_laser(parts: list[str], where: str) -> tuple[str, tuple[float, ...], NDArray[np.float64]]:
    """A ROBOTLASER1 line's geometry and values as `_parse_line`'s."""
    if len(parts) < 24:
        raise MapFormatError(f"{where}: expected at least 24 fields, got {len(parts)}")
    n = _count(parts[8:9], where, "beam", 1, MAX_BEAMS)
    remissions = _count(parts[9 + n : 10 + n], where, "remission", 0, MAX_BEAMS - n)
    r = 10 + n + remissions  # the laser's pose
    if len(parts) != r + 14:
        raise MapFormatError(f"{where}: expected {n} ranges, {remissions} remissions and 23 more fields")
    start, _, resolution, maximum = _numbers(parts[2:6], where)
    poses = _numbers(parts[r : r + 6] + parts[r + 11 : r + 12], where)
    if not all(math.isfinite(v) for v in (start, resolution, maximum, *poses)) or resolution <= 0 or maximum <= 0:
        raise MapFormatError(f"{where}: non-finite pose or timestamp, or an angle step or maximum range not > 0")
    values = np.array(_numbers(parts[9 : 9 + n], where) + poses)
    return "ROBOTLASER1", (n, start, resolution, maximum), values


def _laser_offset(line: str, where: str) -> float:
    """The value of a PARAM robot_frontlaser_offset line [m]; MapFormatError naming `where`
    unless it is a number within MAX_LASER_OFFSET_M of the centre."""
    value = _numbers(line.split()[2:3], where)
    if len(value) != 1 or not (math.isfinite(value[0]) and abs(value[0]) <= MAX_LASER_OFFSET_M):
        raise MapFormatError(f"{where}: expected an offset of at most {MAX_LASER_OFFSET_M:g} m")
    return value[0]


def in_time_order(stamps: NDArray[np.float64]) -> NDArray[np.bool_]:
    """The largest set of entries whose stamps increase strictly in file order (a longest
    increasing subsequence, O(n log n)), of several such the one keeping the earliest entries: a
    glitched stamp drops itself, not every entry after it."""
    n = len(stamps)
    longest_from = np.zeros(n, dtype=np.int64)  # the longest increasing run starting at each entry
    tails: list[float] = []  # over the entries after it, read backwards: least -stamp ending a run of each length
    for i in range(n - 1, -1, -1):
        k = bisect.bisect_left(tails, -stamps[i])
        tails[k : k + 1] = [-stamps[i]]
        longest_from[i] = k + 1
    keep = np.zeros(n, dtype=bool)
    need, last = len(tails), -np.inf
    for i in range(n):  # the first entry that can still start a longest run, in turn
        if need and stamps[i] > last and longest_from[i] == need:
            keep[i], need, last = True, need - 1, stamps[i]
    return keep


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
    scans: dict[str, list[tuple[int, tuple[float, ...], NDArray[np.float64]]]] = {k: [] for k in SCAN_TYPES}
    # (line, beam geometry, values) of each scan line type
    odom: list[NDArray[np.float64]] = []
    skipped = {"beam_count": 0, "stamp_order": 0, "odom_order": 0, "truncated_end": 0}
    values_read, limit, laser_offset = 0, max_map_cells(), 0.0
    robot_laser_error: MapFormatError | None = None
    try:
        with (
            inputs.open_regular(path) as raw,
            io.TextIOWrapper(gzip.GzipFile(fileobj=raw) if gz else raw, "utf-8") as fh,
        ):
            for n, line in enumerate(iter(partial(fh.readline, MAX_LINE_CHARS), ""), start=1):
                if len(line) == MAX_LINE_CHARS and not line.endswith("\n"):
                    raise MapFormatError(f"{path}: line {n} is longer than {MAX_LINE_CHARS} characters")
                if line.startswith("ROBOTLASER1") and scans["FLASER"]:  # a FLASER log's: not read
                    continue
                try:
                    entry = _parse_line(line, f"{path}: line {n}")
                except MapFormatError as exc:
                    if not line.endswith("\n"):
                        skipped["truncated_end"] += 1  # the last line, cut short (a logger stopped mid-write)
                        break
                    if not line.startswith("ROBOTLASER1"):
                        raise
                    robot_laser_error = robot_laser_error or exc  # an error only if no FLASER line follows
                    continue
                if entry is None:
                    if line.startswith("PARAM robot_frontlaser_offset "):
                        laser_offset = _laser_offset(line, f"{path}: line {n} (PARAM robot_frontlaser_offset)")
                    continue
                kind, geometry, values = entry
                values_read += len(values)
                if values_read > limit:
                    raise MapFormatError(f"{path}: more than {limit} values (NAVLEARN_MAX_MAP_CELLS)")
                if kind == "ODOM":
                    odom.append(values)
                    continue
                if kind == "FLASER" and scans["ROBOTLASER1"]:  # a log of both: its FLASER lines are read
                    values_read -= sum(len(v) for _, _, v in scans["ROBOTLASER1"])
                    scans["ROBOTLASER1"].clear()
                scans[kind].append((n, geometry, values))  # the ranges, two poses and a stamp
    except EOFError:  # a gzip file cut short: the lines before the cut are kept
        skipped["truncated_end"] += 1
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFormatError(f"{path}: cannot read the log ({exc})") from None
    if robot_laser_error is not None and not scans["FLASER"]:
        raise robot_laser_error
    scan_type = next((kind for kind in SCAN_TYPES if scans[kind]), None)  # FLASER's where a log has both
    if scan_type is None:
        raise MapFormatError(f"{path}: no FLASER or ROBOTLASER1 lines; not a CARMEN log with laser scans")
    lines = scans[scan_type]
    geometries = [geometry for _, geometry, _ in lines]
    geometry = max(dict.fromkeys(geometries), key=geometries.count)  # the most common (the first of a tie)
    beams = int(geometry[0])
    kept = [scan for scan in lines if scan[1] == geometry]
    skipped["beam_count"] = len(lines) - len(kept)
    in_order = in_time_order(np.array([values[-1] for _, _, values in kept]))
    skipped["stamp_order"] = len(kept) - int(in_order.sum())
    if skipped["stamp_order"] > MAX_OUT_OF_ORDER * len(kept):
        first = next(i for i in range(1, len(kept)) if not kept[i][2][-1] > kept[i - 1][2][-1])
        raise MapFormatError(
            f"{path}: line {kept[first][0]}'s scan time goes back {kept[first - 1][2][-1] - kept[first][2][-1]:.3f} s; "
            f"kept in time order, {skipped['stamp_order']} of {len(kept)} scans would be dropped (a clock reset, "
            "or two logs joined?)"
        )
    kept = [scan for scan, keep in zip(kept, in_order, strict=True) if keep]
    odom_table = np.array(odom, dtype=np.float64).reshape(-1, 7)
    odom_in_order = in_time_order(odom_table[:, 6])
    skipped["odom_order"] = len(odom_table) - int(odom_in_order.sum())
    odom_table = odom_table[odom_in_order]
    table = np.stack([values for _, _, values in kept])
    ranges = table[:, :beams]
    invalid = ~(ranges > 0)  # NaN and <= 0
    angles = beam_angles(beams)
    if scan_type == "ROBOTLASER1":
        range_max = min(range_max, geometry[3])
        angles = geometry[1] + geometry[2] * np.arange(beams, dtype=np.float64)
        laser_offset = _mount_offset(table[:, beams : beams + 3], table[:, beams + 3 : beams + 6], path)
    ranges = np.where(invalid | (ranges >= range_max), np.inf, ranges)
    return CarmenLog(
        ranges=ranges,
        angles=angles,
        poses=table[:, beams : beams + 3],
        odom_poses=table[:, beams + 3 : beams + 6],
        stamps=table[:, beams + 6],
        odom_times=odom_table[:, 6],
        velocities=odom_table[:, 3:5],
        range_max=float(range_max),
        invalid_ranges=int(invalid.sum()),
        skipped=skipped,
        laser_offset=laser_offset,
        scan_type=scan_type,
    )


def _mount_offset(laser: NDArray[np.float64], robot: NDArray[np.float64], path: Path) -> float:
    """How far ahead of the robot poses (N, 3) the laser poses (N, 3) lie [m] (the median over
    the scans); MapFormatError naming `path` for a laser mounted off the robot's axis or facing
    another way than forward (beyond MAX_MOUNT_ERROR), or more than MAX_LASER_OFFSET_M away."""
    c, s = np.cos(robot[:, 2]), np.sin(robot[:, 2])
    d = laser[:, :2] - robot[:, :2]
    ahead, side = np.median(c * d[:, 0] + s * d[:, 1]), np.median(-s * d[:, 0] + c * d[:, 1])
    turn = laser[:, 2] - robot[:, 2]
    yaw = float(np.arctan2(np.median(np.sin(turn)), np.median(np.cos(turn))))  # about +-pi too (backwards)
    if abs(side) > MAX_MOUNT_ERROR[0] or abs(yaw) > MAX_MOUNT_ERROR[1] or abs(ahead) > MAX_LASER_OFFSET_M:
        raise MapFormatError(
            f"{path}: the laser sits {ahead:.3f} m ahead, {side:.3f} m to the side and {math.degrees(yaw):.1f} "
            f"degrees turned on the robot; the replay takes a laser on the robot's axis facing forward, at most "
            f"{MAX_LASER_OFFSET_M:g} m away"
        )
    return float(ahead)
