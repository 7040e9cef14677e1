"""Behaviour cloning and PPO fine-tuning of the learned DWA on tiny configs."""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.config import load_yaml
from navlearn.control.learned.model import load_model
from navlearn.errors import ConfigError, InputError
from navlearn.train import bc, ppo
from navlearn.train.common import with_overrides


@pytest.fixture(scope="module")
def tiny_bc(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bc")
    bc.train(bc.preset("tiny"), out, progress=False)
    return out


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_bc_loss_falls_and_writes_its_run_folder(tiny_bc: Path):
    rows = _rows(tiny_bc / "metrics.csv")
    first_round = [float(r["train_loss"]) for r in rows if r["round"] == "0"]
    assert len(first_round) == 3 and first_round[-1] < 0.9 * first_round[0]
    assert {r["round"] for r in rows} == {"0", "1"}  # plain BC, then one DAgger round
    summary = json.loads((tiny_bc / "summary.json").read_text())
    assert 0.0 <= summary["meta"]["episode_accuracy"] <= 1.0 and summary["val"]["samples"] > 50
    model, card = load_model(tiny_bc / "best.pt")
    assert card["metrics"] == summary and card["data"]["train"]["scenario_seeds"][0] == bc.SPLIT_SEED_BASE["train"]
    assert card["data"]["dagger_samples"][0] > 0
    assert model.config.hidden == (32,)
    assert load_yaml(bc.BCConfig, tiny_bc / "config.yaml") == bc.preset("tiny")  # the resolved config, beside
    data = {s: bc.load_data(tiny_bc, s) for s in ("train", "val", "meta", "dagger1")}
    assert all(len(d["obs"]) == len(d["label"]) > 0 for d in data.values())
    assert (data["train"]["label"] >= 0).all() and (data["train"]["label"] < 63).all()


def test_bc_splits_are_disjoint_maps():
    bases = sorted(bc.SPLIT_SEED_BASE.values())
    sizes = [n for n in bc.preset("paper").data.episodes.values()] + list(bc.preset("quick").data.episodes.values())
    assert all(b - a > max(sizes) for a, b in zip(bases, bases[1:], strict=False))
    assert bases[0] > 900_011 and ppo.PPO_SEEDS[0] > bases[-1] + max(sizes)


def test_bc_is_deterministic_and_resumes(tiny_bc: Path, tmp_path: Path):
    for name in ("data_train.npz", "data_val.npz", "data_meta.npz", "data_dagger1.npz"):
        (tmp_path / name).write_bytes((tiny_bc / name).read_bytes())
    bc.train(bc.preset("tiny"), tmp_path, progress=False)
    a, b = load_model(tiny_bc / "best.pt")[0].state_dict(), load_model(tmp_path / "best.pt")[0].state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(ConfigError, match=r"another config \(it differs in lr; only epochs may change\)"):
        bc.train(with_overrides(bc.preset("tiny"), lr=5e-4), tmp_path, progress=False)
    with pytest.raises(ConfigError, match="epochs may change only during round 0"):  # round 0 had 3
        bc.train(with_overrides(bc.preset("tiny"), epochs=5), tmp_path, progress=False)
    (tmp_path / "last.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(InputError, match="cannot read the checkpoint"):
        bc.train(bc.preset("tiny"), tmp_path, progress=False)


DATA_FILES = ("data_train.npz", "data_val.npz", "data_meta.npz", "data_dagger1.npz")


def test_bc_resumed_with_fewer_epochs_than_it_trained_is_refused(tiny_bc: Path, tmp_path: Path):
    """Round 0's epochs were not checked: --epochs 10 on a 25-epoch run wrote a card and
    config.yaml saying 10 (a training review's finding)."""
    for name in DATA_FILES[:3]:
        (tmp_path / name).write_bytes((tiny_bc / name).read_bytes())
    config = with_overrides(bc.preset("tiny"), dagger_rounds=0, epochs=2)
    bc.train(config, tmp_path, progress=False)
    with pytest.raises(ConfigError, match="has trained 2 epochs, more than --epochs 1; give --epochs 2 or more"):
        bc.train(with_overrides(config, epochs=1), tmp_path, progress=False)


def test_a_resumed_bc_runs_card_names_the_command_and_epochs_that_finished_it(tiny_bc: Path, tmp_path: Path):
    """A resume with more epochs whose new epochs did not beat best.pt kept the first command's
    card: epochs 1 and its command, for a model of a 2-epoch run."""
    for name in DATA_FILES[:3]:
        (tmp_path / name).write_bytes((tiny_bc / name).read_bytes())
    short = with_overrides(bc.preset("tiny"), dagger_rounds=0, epochs=1, lr=1.0)  # its 2nd epoch is worse
    bc.train(short, tmp_path, progress=False, command="navlearn train bc --epochs 1")
    bc.train(with_overrides(short, epochs=2), tmp_path, progress=False, command="navlearn train bc --epochs 2")
    losses = [float(row["val_loss"]) for row in _rows(tmp_path / "metrics.csv")]
    assert len(losses) == 2 and losses[1] > losses[0]  # so best.pt is the first command's epoch
    card = load_model(tmp_path / "best.pt")[1]
    assert card["config"]["epochs"] == 2 and card["command"] == "navlearn train bc --epochs 2"


def test_a_refused_bc_run_leaves_the_folders_data_and_dagger_data_of_another_run_is_not_reused(
    tiny_bc: Path, tmp_path: Path
) -> None:
    """A resume refused for its config collected the teacher's data again first, overwriting the
    folder's; DAgger samples of another seed's run were reused without a word."""
    for name in (*DATA_FILES, "last.pt"):
        (tmp_path / name).write_bytes((tiny_bc / name).read_bytes())
    before = {name: (tmp_path / name).read_bytes() for name in DATA_FILES}
    other = bc.preset("tiny")
    other = with_overrides(other, data=with_overrides(other.data, episodes={**other.data.episodes, "train": 3}))
    with pytest.raises(ConfigError, match=r"another config \(it differs in data.episodes.train;"):
        bc.train(other, tmp_path, progress=False)
    assert {name: (tmp_path / name).read_bytes() for name in DATA_FILES} == before
    (tmp_path / "last.pt").unlink()  # "delete it to start over", with another seed
    bc.train(with_overrides(bc.preset("tiny"), seed=1), tmp_path, progress=False)
    assert (tmp_path / "data_train.npz").read_bytes() == before["data_train.npz"]  # the teacher's: the seed's not
    assert (tmp_path / "data_dagger1.npz").read_bytes() != before["data_dagger1.npz"]  # seed 0's model drove those


def test_an_interrupted_teacher_collection_resumes_at_its_next_episode(
    tiny_bc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A Ctrl-C at episode 70 of 150 kept none of them: the split was written only once whole."""
    original, ran = bc.teacher_episode, []

    def stopped_at_the_second(data, split, driver, noise_seed, i):  # type: ignore[no-untyped-def]
        if split == "train" and len(ran) == 1:
            raise KeyboardInterrupt
        ran.append((split, i))
        return original(data, split, driver, noise_seed, i)

    monkeypatch.setattr(bc, "teacher_episode", stopped_at_the_second)
    with pytest.raises(KeyboardInterrupt):
        bc.load_or_collect(bc.preset("tiny").data, tmp_path, progress=False)
    assert len(list((tmp_path / ".data_train.episodes").iterdir())) == 1
    monkeypatch.setattr(bc, "teacher_episode", lambda *a: ran.append(a[1:]) or original(*a))
    splits = bc.load_or_collect(bc.preset("tiny").data, tmp_path, progress=False)
    episodes = bc.preset("tiny").data.episodes
    assert len(ran) == sum(episodes.values())  # the kept episode was not collected again
    for split in bc.SPLITS:
        whole = bc.load_data(tiny_bc, split)  # an uninterrupted collection's
        assert all(np.array_equal(splits[split][k], whole[k]) for k in whole)
    assert not (tmp_path / ".data_train.episodes").exists()
    (tmp_path / ".data_val.episodes").mkdir()  # left by a kill between the split's write and the folder's removal
    (tmp_path / ".data_val.episodes" / "000000.npz").write_bytes(b"kept")
    bc.load_or_collect(bc.preset("tiny").data, tmp_path, progress=False)
    assert not (tmp_path / ".data_val.episodes").exists()
    fresh = tmp_path / "not" / "made"  # its folder is made, as before episodes were kept
    assert set(bc.load_or_collect(bc.preset("tiny").data, fresh, progress=False)) == set(bc.SPLITS)


def _flip_a_compressed_byte(path: Path) -> None:
    """Flip the first byte of `path` whose flip makes np.load raise zlib.error."""
    import zlib

    good = path.read_bytes()
    for pos in range(len(good) // 3, len(good) - 100, 7):
        bad = bytearray(good)
        bad[pos] ^= 0xFF
        path.write_bytes(bytes(bad))
        try:
            with np.load(path) as f:
                [f[k] for k in f.files]
        except zlib.error:
            return
        except Exception:  # noqa: S112 - another damage: try the next byte
            continue
    raise AssertionError("no byte flip gave a zlib error")


def test_bc_stopped_at_the_first_best_of_a_dagger_round_resumes_to_the_same_model(
    tiny_bc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Killed after round 1 wrote its first best.pt, before its checkpoint: the round starts again
    from round 0's best (not from that best.pt), its metrics row once; a damaged data file is
    collected again."""
    for name in ("data_train.npz", "data_val.npz", "data_meta.npz", "data_dagger1.npz"):
        (tmp_path / name).write_bytes((tiny_bc / name).read_bytes())
    (tmp_path / "data_val.npz").write_bytes((tiny_bc / "data_val.npz").read_bytes()[:100])  # truncated
    _flip_a_compressed_byte(tmp_path / "data_meta.npz")  # np.load raises zlib.error: collected again too
    original = bc.save_model

    def killed_after_round_1s_first_best(path, model, card):  # type: ignore[no-untyped-def]
        original(path, model, card)
        if card["metrics"]["round"] == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(bc, "save_model", killed_after_round_1s_first_best)
    with pytest.raises(KeyboardInterrupt):
        bc.train(bc.preset("tiny"), tmp_path, progress=False)
    monkeypatch.setattr(bc, "save_model", original)
    bc.train(bc.preset("tiny"), tmp_path, progress=False)
    a, b = load_model(tiny_bc / "best.pt")[0].state_dict(), load_model(tmp_path / "best.pt")[0].state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (tmp_path / "metrics.csv").read_text() == (tiny_bc / "metrics.csv").read_text()
    assert (tmp_path / "summary.json").read_text() == (tiny_bc / "summary.json").read_text()


def test_missing_bc_data_is_an_input_error(tmp_path: Path):
    with pytest.raises(InputError, match="data_val.npz"):
        bc.load_data(tmp_path, "val")
    with pytest.raises(ConfigError, match="preset"):
        bc.preset("huge")


def test_ppo_actor_starts_with_the_bc_log_probabilities(tiny_bc: Path):
    from stable_baselines3 import PPO

    from navlearn.sim.env import DWASelectEnv

    model, _ = load_model(tiny_bc / "best.pt")
    env = DWASelectEnv(scenario_seeds=ppo.PPO_SEEDS)
    agent = PPO(
        ppo.SoftMaskPolicy,
        env,
        n_steps=32,
        batch_size=32,
        policy_kwargs={"selector": {"hidden": [32], "beta": model.config.beta}, "critic_hidden": (16,)},
        device="cpu",
    )
    agent.policy.actor.load_state_dict(model.state_dict())
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)])
    x = torch.from_numpy(obs)
    actions = torch.arange(4) * 15
    with torch.no_grad():
        expected = torch.log_softmax(model(x), dim=1)
        _, log_prob, _ = agent.policy.evaluate_actions(x, actions)
        dist = agent.policy.get_distribution(x)
    assert torch.allclose(log_prob, expected[torch.arange(4), actions], atol=1e-6)
    assert torch.allclose(dist.distribution.logits, expected, atol=1e-6)


def test_ppo_runs_a_few_hundred_steps_and_keeps_the_actor_format(tiny_bc: Path, tmp_path: Path):
    summary = ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)
    assert summary["best"]["timesteps"] in (0, 128, 256) and 0.0 <= summary["val"]["accuracy"] <= 1.0
    rows = _rows(tmp_path / "validation.csv")
    assert [int(r["timesteps"]) for r in rows] == [0, 128, 256]
    assert "time/fps" in (tmp_path / "metrics.csv").read_text().splitlines()[0].split(",")  # SB3's columns, any order
    model, card = load_model(tmp_path / "best.pt")
    assert card["bc"]["data"]["train"]["episodes"] >= 1 and model.config.hidden == (32,)
    assert load_yaml(ppo.PPOConfig, tmp_path / "config.yaml") == ppo.preset("tiny")
    with pytest.raises(ConfigError, match="another config"):
        ppo.train(with_overrides(ppo.preset("tiny"), ent_coef=0.5), tiny_bc / "best.pt", tmp_path, progress=False)
    with pytest.raises(InputError, match="no such"):
        ppo.train(ppo.preset("tiny"), tmp_path / "missing.pt", tmp_path / "x", progress=False)
    with pytest.raises(InputError, match=r"is a folder, not a learned-DWA model file \(its model file: .*best.pt\)"):
        ppo.train(ppo.preset("tiny"), tiny_bc, tmp_path / "x", progress=False)  # the BC run folder


def test_ppo_interrupted_resumes_keeping_every_row_once(
    tiny_bc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original, calls = ppo.validation_return, []

    def stopped_in_the_second_chunk(*args):  # type: ignore[no-untyped-def]
        calls.append(1)
        if len(calls) == 3:  # the BC model's, chunk 1's, then Ctrl-C in chunk 2's validation
            raise KeyboardInterrupt
        return original(*args)

    monkeypatch.setattr(ppo, "validation_return", stopped_in_the_second_chunk)
    with pytest.raises(KeyboardInterrupt):
        ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)
    monkeypatch.setattr(ppo, "validation_return", original)
    assert [r["timesteps"] for r in _rows(tmp_path / "validation.csv")] == ["0", "128"]
    meta = json.loads((tmp_path / "run.json").read_text())
    del meta["config"]["reward"]["progress_on"]  # a run begun before the field existed
    (tmp_path / "run.json").write_text(json.dumps(meta))
    ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)  # it resumes
    assert [r["timesteps"] for r in _rows(tmp_path / "validation.csv")] == ["0", "128", "256"]
    metrics = (tmp_path / "metrics.csv").read_text()
    rows = _rows(tmp_path / "metrics.csv")
    assert [r["time/total_timesteps"] for r in rows] == ["128", "256"]  # one row per iteration, both chunks'
    assert [r["train/n_updates"] for r in rows] == ["1", "2"] and all(r["time/fps"] for r in rows)
    assert list(rows[0]) == sorted(rows[0])  # SB3's order is a set's, another in each process
    ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)  # finished: nothing to do
    assert (tmp_path / "metrics.csv").read_text() == metrics
    other_bc = tmp_path / "other_bc.pt"
    other_bc.write_bytes((tiny_bc / "best.pt").read_bytes() + b"\0")
    with pytest.raises(ConfigError, match="another BC model"):
        ppo.train(ppo.preset("tiny"), other_bc, tmp_path, data=tiny_bc, progress=False)


def test_ppo_metrics_hold_one_row_per_iteration_with_its_own_update():
    """SB3 writes an iteration's rollout row before its update: the losses were a row late."""
    head = {"time/fps": "", "time/total_timesteps": "", "train/loss": ""}
    sb3 = [
        head | {"time/fps": "9", "time/total_timesteps": "128"},
        head | {"time/fps": "8", "time/total_timesteps": "256", "train/loss": "1.5"},  # iteration 1's update
        head | {"time/total_timesteps": "256", "train/loss": "0.5"},  # iteration 2's, dumped after learn
    ]
    assert ppo._iteration_rows(sb3) == [
        {"time/fps": "9", "time/total_timesteps": "128", "train/loss": "1.5"},
        {"time/fps": "8", "time/total_timesteps": "256", "train/loss": "0.5"},
    ]


def test_ppo_killed_after_last_zip_keeps_the_chunks_better_best(
    tiny_bc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scores = iter([{"val_return": 1.0, "val_success": 0.0}, {"val_return": 5.0, "val_success": 0.0}])
    monkeypatch.setattr(ppo, "validation_return", lambda *a: next(scores, {"val_return": 0.0, "val_success": 0.0}))
    original = ppo.save_model

    def killed_before_the_chunks_best(path, model, card):  # type: ignore[no-untyped-def]
        if card["metrics"]["best"]["timesteps"] > 0:
            raise KeyboardInterrupt  # last.zip of chunk 1 is written, its better best.pt is not
        original(path, model, card)

    monkeypatch.setattr(ppo, "save_model", killed_before_the_chunks_best)
    with pytest.raises(KeyboardInterrupt):
        ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)
    monkeypatch.setattr(ppo, "save_model", original)
    summary = ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)
    assert summary["best"] == {"timesteps": 128, "val_return": 5.0, "val_success": 0.0}
    assert load_model(tmp_path / "best.pt")[1]["metrics"]["best"]["timesteps"] == 128


def test_ppo_config_names_its_robots_and_realism():
    config = with_overrides(ppo.preset("tiny"), robots=("jackal", "jackal_fast"), realism="realistic")
    assert config.robots == ("jackal", "jackal_fast") and config.realism == "realistic"
    with pytest.raises(ConfigError, match="unknown robot profile 'roomba'"):
        with_overrides(ppo.preset("tiny"), robots=("roomba",))
    with pytest.raises(ConfigError, match="at least one robot"):
        with_overrides(ppo.preset("tiny"), robots=())
    with pytest.raises(ConfigError, match="unknown realism profile 'foggy'"):
        with_overrides(ppo.preset("tiny"), realism="foggy")


def test_successes_only_drops_the_teachers_failed_episodes_and_keeps_the_rest():
    robots = ("turtlebot3_burger", "jackal", "jackal_fast")
    every, kept = bc.DataConfig(robots=robots), bc.DataConfig(robots=robots, successes_only=True)
    failed = bc.teacher_episode(every, "val", None, 0, 5)  # the Jackal at 2 m/s times out on this map
    assert len(failed["label"]) > 0 and len(bc.teacher_episode(kept, "val", None, 0, 5)["label"]) == 0
    a, b = bc.teacher_episode(every, "val", None, 0, 0), bc.teacher_episode(kept, "val", None, 0, 0)
    assert len(a["label"]) > 0 and all(np.array_equal(a[k], b[k]) for k in a)


def test_training_leaves_torch_threads_as_it_found_them(tiny_bc: Path, tmp_path: Path):
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        ppo.train(ppo.preset("tiny"), tiny_bc / "best.pt", tmp_path, progress=False)
        assert torch.get_num_threads() == 2  # trained on one, restored after
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize(
    ("count", "message"),
    [
        (2.5, "DataConfig.episodes.train must be an integer, got 2.5"),  # was a TypeError from range()
        ("2", "DataConfig.episodes.train must be a number, got '2'"),
        (None, "DataConfig.episodes.train must be a number, got None"),
        (True, "DataConfig.episodes.train must be a number, got True"),  # was one episode
        (0, "DataConfig.episodes.train must be >= 1, got 0"),
        (10**8, "DataConfig.episodes.train must be <= 1000000, got 100000000"),  # ran silently for hours
    ],
)
def test_bc_episode_counts_are_whole_numbers_within_bounds(count: object, message: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(message)):
        bc.DataConfig(episodes={"train": count, "val": 1, "meta": 1})  # type: ignore[dict-item]
    assert bc.DataConfig(episodes={"train": 2.0, "val": 1, "meta": 1}).episodes["train"] == 2  # type: ignore[dict-item]


def test_a_ppo_batch_that_does_not_divide_the_rollout_is_refused() -> None:
    """batch_size 100 of 2048 rollout samples: SB3 cut the last mini-batch short, warning raw."""
    with pytest.raises(
        ConfigError, match=re.escape("PPOConfig.batch_size must divide n_steps x n_envs = 2048, got 100")
    ):
        ppo.PPOConfig(batch_size=100)
    for name in ("tiny", "fast", "paper"):  # the presets divide
        ppo.preset(name)


def test_a_robot_file_edited_between_runs_is_another_config(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """The resume checks compared a robot profile file's path, not its contents: a run resumed
    after `v_max` changed in it reused data collected with the old robot (a training review's
    finding)."""
    from dataclasses import asdict, replace

    from navlearn.train.common import config_key

    monkeypatch.chdir(tmp_path)
    robot = tmp_path / "bot.yaml"
    robot.write_text("name: bot\nradius: 0.2\nv_max: 0.4\nw_max: 2.0\nacc_v: 1.0\nacc_w: 2.0\n")
    preset = bc.preset("tiny")
    config = replace(preset, data=replace(preset.data, robots=("bot.yaml", "jackal")))
    before = config_key(config)
    assert before["data"]["robots"][0].startswith("bot.yaml#sha256:") and before["data"]["robots"][1] == "jackal"
    robot.write_text(robot.read_text().replace("v_max: 0.4", "v_max: 0.3"))
    after = config_key(config)
    assert after != before and after["data"]["robots"][1] == "jackal"
    assert config_key(preset) == json.loads(json.dumps(asdict(preset)))  # robot names alone: the key as before
