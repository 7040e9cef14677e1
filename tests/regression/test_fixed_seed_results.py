"""The stack redesign (and any later refactor) changes no result by accident: every recorded
closed-loop run, global plan and behaviour-cloning sample is recomputed and compared with
`tests/data/regression/*.json` (timing fields aside). An intended change re-records with
`python -m tests.regression.record` and names its reason in the commit."""

from __future__ import annotations

import json

import pytest

from tests.regression.record import (
    LOCAL_SUITES,
    RECORD_DIR,
    bc_records,
    global_records,
    local_result,
    local_trials,
    trial_name,
)


def _recorded(name: str) -> dict:
    return json.loads((RECORD_DIR / f"{name}.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("suite", list(LOCAL_SUITES))
def test_closed_loop_runs_are_unchanged(suite: str) -> None:
    recorded = _recorded(f"local_{suite}")
    now = {trial_name(t): local_result(t) for t in local_trials(suite)}
    assert sorted(now) == sorted(recorded)
    # fields added since the record are additions, not changes
    changed = [name for name in recorded if {k: now[name].get(k) for k in recorded[name]} != recorded[name]]
    assert not changed, f"{len(changed)} runs changed, e.g. {changed[0]}: {now[changed[0]]} != {recorded[changed[0]]}"


@pytest.mark.slow
def test_global_plans_are_unchanged() -> None:
    assert global_records() == _recorded("global")


@pytest.mark.slow
def test_behaviour_cloning_samples_are_unchanged() -> None:
    assert bc_records() == _recorded("bc")
