"""The shipped `fast` learned DWA models (bc_fast, ppo_fast): the paper's 511 observation, and the
Jackal at its controller's 2 m/s through BARN worlds under the realistic profile."""

from __future__ import annotations

from dataclasses import replace

import pytest

from navlearn.control.kinematics import JACKAL_FAST
from navlearn.registry import make_local_planner
from navlearn.sim.episode import run_episode
from navlearn.sim.realism import realism_profile
from navlearn.sim.scenarios import barn_scenario


@pytest.mark.parametrize("name", ["bc_fast", "ppo_fast"])
def test_the_fast_models_drive_the_fast_jackal_through_barn_worlds(name: str, external_data) -> None:  # type: ignore[no-untyped-def]
    planner = make_local_planner(name, JACKAL_FAST)
    assert planner.selector.obs_size == 511  # type: ignore[attr-defined]
    realistic = realism_profile("realistic")
    for world in (3, 99, 195):  # worlds the shipped bc/ppo (trained on slower robots) also cross
        scenario = replace(
            barn_scenario(external_data / "barn" / "grid_files" / f"grid_{world}.npy"), robot="jackal_fast"
        )
        record = run_episode(scenario, planner.fresh(), seed=0, realism=realistic)
        assert record.outcome == "success", (name, world, record.outcome)
        assert record.commands[:, 0].max() > 0.6  # faster than BARN's 0.5 m/s Jackal can go
