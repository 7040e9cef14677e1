"""Typed results of closed-loop runs and the one metric table.

`RunResult` is one run of a suite (what `runs.jsonl` holds, one JSON object per line: `to_dict`
and `from_dict` round-trip it). `METRICS` is the table of every aggregated metric: its key in
the summaries, its label and unit in `table.md`, its definition in the reports, the run field
it averages and over which runs (all, or the successful ones). Aggregation, the Markdown table,
the report's definitions and the JSON summaries all read it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from navlearn.config import fits
from navlearn.errors import InputError


class Outcome(str, enum.Enum):
    """How an episode ended (its JSON value is the lower-case name)."""

    SUCCESS = "success"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    NO_PATH = "no_path"


@dataclass(frozen=True)
class Metric:
    """One aggregated metric: `key` in the summaries, computed as the mean (and std) of the run
    field `source` (`"outcome:<name>"`: 1 if the run ended so; `"success"`: the suite's success)
    over all runs or over the successful runs only; `scale` turns the mean into the table's unit
    (100 for a percentage)."""

    key: str
    label: str
    definition: str
    source: str
    over: str = "all"
    """"all" runs or "success"ful runs only."""
    scale: float = 1.0
    in_table: bool = True
    suites: tuple[str, ...] = ()
    """The suites whose tables show it (empty: every suite's)."""
    ideal_zero: bool = False
    """0 by construction in the ideal simulator, which executes within its period every command
    inside the robot's dynamic window (one outside it, as a recovery's stop at speed, is not): where
    every run gives 0, a table says so."""

    def shown_in(self, suite: str) -> bool:
        """Whether the table of `suite` has this metric's row."""
        return self.in_table and (not self.suites or suite in self.suites)

    def column(self, runs: Sequence[RunResult]) -> list[float]:
        """The values this metric averages."""
        rows = [r for r in runs if r.succeeded] if self.over == "success" else list(runs)
        if self.source == "success":
            return [float(r.succeeded) for r in rows]
        if self.source.startswith("outcome:"):
            return [float(r.outcome.value == self.source.partition(":")[2]) for r in rows]
        values = [getattr(r, self.source) for r in rows]
        return [float(v) for v in values if v is not None]


METRICS = (
    Metric("success_rate", "Success rate (%)", "share of runs that come within the local planner's goal "
           "tolerance (0.15 m) before the scenario's time limit without a collision, judged as the robot judges it, "
           "on its pose estimate (the true pose under the ideal profile; the final goal error is the true pose's; "
           "BARN: the true pose within 1 m of the goal within 100 s of the robot's first 0.1 m)",
           "success", scale=100.0),
    Metric("true_success_rate", "Success on the true pose (%)", "share of runs that succeeded and whose final "
           "true pose passes the same goal check (the success rate's is on the pose estimate; the same under the "
           "ideal profile; BARN: its own success, already on the true pose)", "succeeded_on_truth", scale=100.0),
    Metric("collision_rate", "Collision rate (%)", "share of runs in which the robot's circular footprint "
           "overlaps an occupied cell of the true grid (the known map plus the unmapped obstacles), leaves the grid "
           "or overlaps a mover", "outcome:collision", scale=100.0),
    Metric("mover_collision_rate", "Collisions with movers (%)", "share of runs whose collision touched a "
           "mover (a person's disc, a cart's or a door's box), judged on the true pose; part of the collision rate",
           "mover_collision", scale=100.0),
    Metric("timeout_rate", "Timeout rate (%)", "share of runs that reached the scenario's time limit (BARN: "
           "100 s after the robot first moved 0.1 m, or 10 s without moving)",
           "outcome:timeout", scale=100.0),
    Metric("no_path_rate", "No-path rate (%)", "share of runs that ended at the start because the global planner "
           "found no path for the robot (the reason is each run's no_path_reason)", "outcome:no_path", scale=100.0),
    Metric("path_length_m", "Path length (m)", "driven length sum_k |p[k+1] - p[k]| of the poses p every "
           "control period, over successful runs", "path_length_m", over="success"),
    Metric("time_to_goal_s", "Time to goal (s)", "N dt: control cycles N until the goal was reached (in the "
           "BARN suites within 1 m, where BARN ends a run) times the period dt = 0.1 s, over successful runs",
           "time_s", over="success"),
    Metric("final_goal_error_m", "Final goal error (m)", "distance |p[N] - goal| from the last true pose to the "
           "goal",
           "goal_error_m"),
    Metric("avg_speed_mps", "Avg. speed (m/s)", "path length / (N dt)", "avg_speed_mps"),
    Metric("tracking_rmse_m", "Tracking RMSE (m)", "sqrt(mean_k e[k]^2), e[k] the distance from pose k to the "
           "reference path (the first global plan)", "tracking_rmse_m"),
    Metric("plan_tracking_rmse_m", "Tracking RMSE to the plan in force (m)", "sqrt(mean_k e[k]^2), e[k] the "
           "distance from the true pose at cycle k to the global plan the local planner followed then (the latest "
           "re-plan; the tracking RMSE above measures against the first plan, which re-routes leave behind)",
           "plan_tracking_rmse_m"),
    Metric("rms_jerk_linear", "RMS jerk linear (m/s^3)", "sqrt(mean_k j[k]^2), j[k] = (v[k+1] - 2 v[k] + "
           "v[k-1]) / dt^2 of the executed linear speed v (as the wheel encoders measure it: under a realism profile, "
           "before wheel slip)", "rms_jerk_linear"),
    Metric("rms_jerk_angular", "RMS jerk angular (rad/s^3)", "the same for the executed angular speed w",
           "rms_jerk_angular"),
    Metric("min_clearance_m", "Min. clearance (m)", "smallest distance over the run's states (the final one "
           "included: negative after a collision, the overlap) from the footprint to an occupied cell's square of "
           "the true grid (exact within 1 m of one)", "min_clearance_m"),
    Metric("spl_mean", "SPL", "success weighted by path length, S l / max(p, l): l the shortest collision-free "
           "path in the true world, unmapped obstacles included (A* with no cost or turn penalty, the robot's disc "
           "clear of every occupied square at each cell centre, pulled taut; BARN: to the 1 m circle around the "
           "goal), p the driven length, S 1 on success else 0",
           "spl"),
    Metric("score_mean", "Score (BARN formula)", "S OT / clip(T, 2 OT, 8 OT), OT = reference path length / "
           "2 m/s, T the time from the robot's first 0.1 m to its first state within 1 m of the goal (BARN's "
           "run.py)", "score", suites=("barn", "barn_dynamic")),
    Metric("mean_cross_track_m", "Mean cross-track error to reference (m)", "mean_k e[k] of the same "
           "distances e[k] as the tracking RMSE, from the true poses (the paper's odometry to reference: the same "
           "under the ideal profile)", "mean_cross_track_m"),
    Metric("command_rmse_v", "Command-to-odometry RMSE, v (m/s)", "sqrt(mean_k (v_cmd[k] - v[k+1])^2): each "
           "command against the speed executed over its period", "command_rmse_v", ideal_zero=True),
    Metric("command_rmse_w", "Command-to-odometry RMSE, w (rad/s)", "the same for the angular speed w",
           "command_rmse_w", ideal_zero=True),
    Metric("global_fallback_rate", "Global plans by the fallback (%)", "share of a run's global plans "
           "answered by the global planner's fallback (A* behind the neural planner), averaged over the runs",
           "fallback_share", scale=100.0),
    Metric("intrusion_s", "Personal-space intrusion (s)", "time N_in dt, N_in the control cycles at which "
           "the surface-to-surface distance from the robot's footprint (a disc) to the nearest person's disc is "
           "below 0.5 m, over the runs with people", "intrusion_s"),
    Metric("min_people_distance_m", "Min. distance to people (m)", "smallest surface-to-surface distance "
           "over the run's states (the final one included) from the footprint to a person's disc (negative: overlap), "
           "over the runs with people",
           "min_people_distance_m"),
    Metric("stalls_mean", "Stalls per run", "stalls the navigator recovered from (the robot within "
           "NavigatorConfig.progress_radius of one spot for progress_timeout; 0 with the check off), averaged over "
           "the runs", "stalls"),
    Metric("global_plan_ms", "Global plan time (ms)", "median wall time of the global planner's calls in a run "
           "(the first plan and every re-plan), averaged over the runs", "global_plan_ms"),
)  # fmt: skip


WORST_OF = ("min_clearance_m", "min_people_distance_m")
"""The metrics whose smallest value over the runs `aggregate` also gives ("worst"): a mean of
each run's minimum hides the one run that came closest."""


@dataclass
class RunResult:
    """One closed-loop run of a suite: the trial that names it, the episode's outcome and metrics
    (`navlearn.evaluation.metrics`), the suite's scores and the trajectory arrays."""

    id: str
    suite: str
    key: str
    seed: int
    controller: str
    planners: str
    """The combination's name ("dwa", "neural+ppo")."""
    scenario: str
    outcome: Outcome
    time_s: float
    path_length_m: float
    goal_error_m: float
    reference_length_m: float
    min_clearance_m: float | None
    tracking_rmse_m: float | None
    rms_jerk_linear: float | None
    """None for a run that never moved (no path, or a planner that only stopped), as the other motion metrics."""
    rms_jerk_angular: float | None
    avg_speed_mps: float | None
    mean_abs_speed_mps: float | None
    mean_cross_track_m: float | None
    command_rmse_v: float | None
    command_rmse_w: float | None
    recovery_cycles: int
    replans: int
    shortest_length_m: float
    spl: float | None
    shield_acts: int
    global_plan_ms: float | None
    stalls: int = 0
    """Stalls the navigator recovered from (`NavigatorConfig.progress_timeout`; 0 when off)."""
    global_plans: int = 0
    """Global planner calls in the run (the first plan and every re-plan)."""
    global_fallbacks: int = 0
    """Of them, those answered by the global planner's fallback (A* behind the neural planner)."""
    model: str = ""
    global_planner: str = "astar"
    global_model: str = ""
    fingerprint: str = ""
    robot: str = ""
    """Robot profile driven instead of the scenario's ("" for the scenario's own)."""
    global_max_window: int = 0
    """Largest window side of a neural global planner [coarse cells] (0 for the planner's default)."""
    score: float | None = None
    """BARN's score (the BARN suites); None elsewhere."""
    barn_success: bool | None = None
    """BARN's own success (within 1 m of the goal, no collision); None outside BARN."""
    realism: str = "ideal"
    """Name of the realism profile the run was simulated under."""
    mover_collision: bool = False
    """Whether the run's collision touched a mover."""
    intrusion_s: float | None = None
    """Personal-space intrusion [s] (METRICS); None without people."""
    min_people_distance_m: float | None = None
    """Smallest surface-to-surface distance to a person [m]; None without people."""
    no_path_reason: str = ""
    """Why the global planner found no path, for a run whose outcome is no_path ("" otherwise)."""
    scenario_sha: str = ""
    """Digest of the scenario run (`navlearn.sim.scenarios.scenario_digest`): a resumed folder runs
    again a run whose key now makes another scenario (a map file edited, another navlearn)."""
    plan_tracking_rmse_m: float | None = None
    """Tracking RMSE to the plan in force [m] (METRICS); None for a run without a plan or of an
    earlier version."""
    success_on_truth: bool | None = None
    """Whether the episode succeeded and its final true pose passes the same goal check; None for
    a run of an earlier version."""
    trajectory: dict[str, Any] = field(default_factory=dict)
    """poses (N + 1, 3), velocities (N + 1, 2), reference (M, 2) as lists, and dt [s]."""
    bag: str | None = None
    """The run's ROS 2 bag folder, when written."""

    @property
    def fallback_share(self) -> float:
        """Share of the run's global plans answered by the fallback."""
        return self.global_fallbacks / self.global_plans if self.global_plans else 0.0

    @property
    def succeeded_on_truth(self) -> bool | None:
        """The suite's success judged on the true pose: BARN's (already so), else
        `success_on_truth`."""
        return self.barn_success if self.barn_success is not None else self.success_on_truth

    @property
    def succeeded(self) -> bool:
        """The suite's success: BARN's where it applies, else the episode's."""
        return self.barn_success if self.barn_success is not None else self.outcome is Outcome.SUCCESS

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; optional fields that are None are left out."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["outcome"] = self.outcome.value
        for name in ("barn_success", "bag"):
            if out[name] is None:
                del out[name]
        return out

    @classmethod
    def from_dict(cls, row: dict[str, Any]) -> RunResult:
        """The inverse of `to_dict`; a row without a field this version needs, or with a NaN
        (no metric is ever written as NaN: one without a value is null), is an InputError."""
        hints = typing.get_type_hints(cls)
        for name, value in row.items():
            if name in hints and name != "outcome" and not fits(hints[name], value):
                kind = getattr(hints[name], "__name__", str(hints[name]))
                raise InputError(f"not a run of this navlearn version: {name} must be {kind}, got {value!r:.60}")
            if isinstance(value, float) and math.isnan(value):
                raise InputError(f"not a run of this navlearn version: {name} is NaN")
        try:
            values: dict[str, Any] = {k: v for k, v in row.items() if k in hints} | {"outcome": Outcome(row["outcome"])}
            return cls(**values)
        except (TypeError, ValueError, KeyError) as exc:
            raise InputError(f"not a run of this navlearn version: {exc}") from None


def aggregate(results: Sequence[RunResult]) -> dict[str, dict[str, Any]]:
    """Per planner combination: runs, its planners and the mean of every metric of `METRICS`
    (None with no value), with standard deviations under "std" and the runs each is over (all, or
    the successful ones) under "counts"."""
    out: dict[str, dict[str, Any]] = {}
    for name in dict.fromkeys(r.planners for r in results):
        rows = [r for r in results if r.planners == name]
        summary: dict[str, Any] = {
            "runs": len(rows),
            "global_planner": rows[0].global_planner,
            "local_planner": rows[0].controller,
        }
        std: dict[str, float | None] = {}
        counts: dict[str, int] = {}
        worst: dict[str, float | None] = {}
        for metric in METRICS:
            values = metric.column(rows)
            summary[metric.key] = float(np.mean(values)) if values else None
            std[metric.key] = float(np.std(values)) if values else None
            counts[metric.key] = len(values)
            if metric.key in WORST_OF:
                worst[metric.key] = float(np.min(values)) if values else None
        summary["std"], summary["counts"], summary["worst"] = std, counts, worst
        out[name] = summary
    for name in list(out)[1:]:
        out[name]["paired_success"] = paired_success(results, name, next(iter(out)))
        out[name]["paired_difference"] = {
            key: paired_difference(results, name, next(iter(out)), source) for key, source in PAIRED_METRICS.items()
        }
    return out


PAIRED_METRICS = {"path_length_m": "path_length_m", "time_to_goal_s": "time_s"}
"""Metrics of the successful runs compared run by run (`paired_difference`): summary key -> run field."""
BOOTSTRAP_RESAMPLES = 9999


def paired_difference(results: Sequence[RunResult], name: str, versus: str, source: str) -> dict[str, Any]:
    """How the run field `source` of `name` differs from `versus`'s on the runs both succeeded in
    (same scenario and seed): the pairs, their mean difference (name's less versus') and its 95 %
    bootstrap interval (BCa, 9999 resamples, seeded: the same table every time; None under two
    pairs). The table's means are over each planner's own successes, which need not be the same
    runs; these are."""
    diffs = [mine - theirs for mine, theirs in paired_values(results, name, versus, source)]
    low, high = mean_interval(diffs)
    return {"versus": versus, "pairs": len(diffs), "mean": float(np.mean(diffs)) if diffs else None,
            "low": low, "high": high}  # fmt: skip


def paired_values(results: Sequence[RunResult], name: str, versus: str, source: str) -> list[tuple[float, float]]:
    """(name's, versus') run field `source` on each run both succeeded in (same scenario and seed)."""
    theirs = {(r.key, r.seed): getattr(r, source) for r in results if r.planners == versus and r.succeeded}
    return [
        (getattr(r, source), theirs[r.key, r.seed])
        for r in results
        if r.planners == name and r.succeeded and (r.key, r.seed) in theirs
    ]


BCA_MAX_VALUES = 1000
"""Most values whose interval is BCa: its jackknife holds n x n values (10^4 pairs: 2.5 GB); more
take the percentile interval, which large samples make as good."""


def mean_interval(values: Sequence[float]) -> tuple[float | None, float | None]:
    """The 95 % bootstrap interval of the mean of `values` (BCa up to BCA_MAX_VALUES values, else
    percentile; BOOTSTRAP_RESAMPLES resamples, 1000 at a time, seeded: the same every time);
    (None, None) under two values, the mean twice without spread."""
    if len(values) < 2:
        return None, None
    if np.ptp(values) == 0:  # every value the same: nothing to resample
        return float(values[0]), float(values[0])
    from scipy.stats import bootstrap

    method = "BCa" if len(values) <= BCA_MAX_VALUES else "percentile"
    ci = bootstrap(
        (np.asarray(values),), np.mean, n_resamples=BOOTSTRAP_RESAMPLES, batch=1000, method=method, random_state=0
    )
    return float(ci.confidence_interval.low), float(ci.confidence_interval.high)


def paired_success(results: Sequence[RunResult], name: str, versus: str) -> dict[str, Any]:
    """How the runs of `name` and `versus` on the same scenario and seed differ in success: the
    pairs only `name` won, only `versus` won, and the exact McNemar test's two-sided p-value on
    them (None without a differing pair: no evidence either way)."""
    from scipy.stats import binomtest

    won = {(r.key, r.seed): r.succeeded for r in results if r.planners == versus}
    pairs = [(r.succeeded, won[r.key, r.seed]) for r in results if r.planners == name and (r.key, r.seed) in won]
    only_this = sum(a and not b for a, b in pairs)
    only_versus = sum(b and not a for a, b in pairs)
    differ = only_this + only_versus
    p_value = float(binomtest(only_this, differ, 0.5).pvalue) if differ else None
    return {"versus": versus, "pairs": len(pairs), "only_this": only_this, "only_versus": only_versus,
            "p_value": p_value}  # fmt: skip
