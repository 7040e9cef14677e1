"""PPO fine-tuning of the learned DWA (stable-baselines3's PPO with a custom policy).

The actor is the behaviour-cloning `SelectorMLP` itself, feature scaling and soft validity mask
included: pi(a | o) = softmax(z~), z~ = z + beta (1 - m), so PPO keeps the deployed adjustment
(sb3-contrib's MaskablePPO supports only hard masks). The critic is a separate MLP (tanh) on the
same scaled observation. Before any update the actor's log-probabilities are exactly the BC
model's (a test checks). SB3 supplies the clipped surrogate objective, GAE and the entropy bonus.

Environment: `navlearn/DWASelect-v0` (`sim.env`, the reward of `RewardConfig`: progress,
safety, smoothness, time, goal, collision and timeout terms), `n_envs` copies in the executor's
VecEnv (a DummyVecEnv by default; Ray actors with `--executor ray`), random scenarios on
generated maps whose seeds lie in PPO_SEEDS, apart from the BC splits and from every evaluation
seed.

Each chunk of `eval_every` timesteps: SB3's metrics (metrics.csv, TensorBoard when installed),
the actor exported as a model file, its deterministic (argmax + shield) return on the BC
validation maps (validation.csv), last.zip (atomic), best.pt (the actor with the best validation
return; the chunk 0 entry is the BC model itself) and run.json (the config, the BC model's
digest, the best entry), in that order. An interrupted run resumes from last.zip, its counters
read from the zip itself, the rows of metrics.csv and validation.csv after it dropped, and
best.pt written from it when its chunk's validation row beats run.json's best (a kill after
last.zip); its weights and optimiser state are the chunk's, but the environments start anew, so
the run goes on from there as another run would, not as the uninterrupted one (SB3 saves no
environment or random state).
"""

from __future__ import annotations

import csv
import io
import json
import sys
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn

from navlearn import inputs
from navlearn.atomic import atomic_path, write_text
from navlearn.config import MAX_SEED, check_finite, check_kinds, check_range, from_dict, save_yaml
from navlearn.control.dwa.planner import DWAConfig
from navlearn.control.kinematics import robot_profile
from navlearn.control.learned.model import SelectorConfig, SelectorMLP, load_model, save_model
from navlearn.control.learned.selector import NumpySelector, shield
from navlearn.errors import ConfigError, InputError
from navlearn.evaluation.runner import file_digest
from navlearn.maps import FAMILIES
from navlearn.navigation import NavigatorConfig
from navlearn.parallel import Executor
from navlearn.paths import check_folder, claim_folder
from navlearn.presets import load_preset
from navlearn.sim.crowds import walker_range, with_walker_count
from navlearn.sim.env import MAX_OBSTACLES, DWASelectEnv, RewardConfig
from navlearn.sim.realism import realism_profile
from navlearn.sim.scenarios import random_scenario
from navlearn.train.bc import SPLIT_SEED_BASE, load_data, offline_metrics
from navlearn.train.common import config_key, on_one_torch_thread

MAX_CHECKPOINT_BYTES = 256 << 20
"""Most bytes last.zip's members may unpack to [bytes] (a run's checkpoint holds a few MB)."""
PPO_SEEDS = (4_000_000, 5_000_000)
"""Scenario (map) seeds of the PPO training environments: [low, high)."""


@dataclass(frozen=True)
class PPOConfig:
    """PPO fine-tuning settings (SB3 names)."""

    timesteps: int = 40_000
    """Environment steps in all [-]."""
    n_envs: int = 4
    """Parallel environments [-]."""
    n_steps: int = 512
    """Steps per environment per rollout [-]."""
    batch_size: int = 256
    """Minibatch size of the PPO update [samples]."""
    n_epochs: int = 4
    """Passes over each rollout buffer [-]."""
    learning_rate: float = 3e-5
    """Adam learning rate [-]."""
    gamma: float = 0.99
    """Discount factor per control cycle [-]."""
    gae_lambda: float = 0.95
    """GAE lambda [-]."""
    clip_range: float = 0.1
    """PPO's clipping of the probability ratio [-]."""
    ent_coef: float = 0.001
    """Entropy bonus weight [-]."""
    vf_coef: float = 0.5
    """Value loss weight [-]."""
    critic_hidden: tuple[int, ...] = (128, 128)
    """Hidden widths of the value network [-]."""
    n_obstacles: int = 2
    """Unmapped circular obstacles per training scenario [-]."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward terms (`navlearn.sim.env.RewardConfig`)."""
    dwa: DWAConfig = field(default_factory=DWAConfig)
    """The DWA whose candidates the policy chooses from (the BC model's own)."""
    walkers: tuple[int, int] = (0, 0)
    """Pedestrians per training and validation episode, low..high [-]."""
    react_to_robot: bool = True
    """Whether the pedestrians give way to the robot."""
    distracted: float = 0.0
    """Share of the pedestrians who never notice the robot, the others as `react_to_robot` says
    (`navlearn.sim.crowds.with_walkers`; `mixed` walkers: 0.3) [-]."""
    movers: str = "off"
    """What the DWA is told of the moving obstacles (`NavigatorConfig.movers`: off, lidar, oracle)."""
    robots: tuple[str, ...] = ("turtlebot3_burger",)
    """Robot profiles of the training episodes, one drawn per episode, and of the validation
    episodes, in turn after each pair of map families (as BC's episodes) [-]."""
    realism: str = "ideal"
    """Realism profile of the training and validation episodes (`navlearn.sim.realism`: a name
    or a YAML file)."""
    eval_every: int = 8192
    """Timesteps between validation checks and checkpoints [-]."""
    eval_episodes: int = 8
    """BC validation maps for the deterministic return [-]."""
    seed: int = 0
    """Seed of SB3, the policy's initialisation and the environments [-]."""

    def __post_init__(self) -> None:
        check_kinds("PPOConfig", self)
        check_range("PPOConfig", "timesteps", self.timesteps, 1, 10**9)
        check_range("PPOConfig", "seed", self.seed, 0, MAX_SEED)
        check_range("PPOConfig", "n_envs", self.n_envs, 1, 256)
        check_range("PPOConfig", "n_obstacles", self.n_obstacles, 0, MAX_OBSTACLES, integer=True)
        check_range("PPOConfig", "n_steps", self.n_steps, 2, 10**6)
        check_range("PPOConfig", "batch_size", self.batch_size, 2, 10**6)
        rollout = self.n_steps * self.n_envs
        if rollout % self.batch_size:  # SB3 would cut the last mini-batch short, warning in its raw words
            raise ConfigError(f"PPOConfig.batch_size must divide n_steps x n_envs = {rollout}, got {self.batch_size}")
        check_range("PPOConfig", "n_epochs", self.n_epochs, 1, 1000)
        check_range("PPOConfig", "learning_rate", self.learning_rate, 0.0, 1.0, low_open=True)
        check_range("PPOConfig", "clip_range", self.clip_range, 0.0, 1.0, low_open=True)
        check_range("PPOConfig", "ent_coef", self.ent_coef, 0.0)
        check_range("PPOConfig", "gamma", self.gamma, 0.0, 1.0)
        check_range("PPOConfig", "gae_lambda", self.gae_lambda, 0.0, 1.0)
        check_range("PPOConfig", "vf_coef", self.vf_coef, 0.0)
        check_range("PPOConfig", "distracted", self.distracted, 0.0, 1.0)
        check_finite("PPOConfig", self)
        check_range("PPOConfig", "eval_every", self.eval_every, 1, 10**9)
        check_range("PPOConfig", "eval_episodes", self.eval_episodes, 1, 10_000)
        object.__setattr__(self, "walkers", walker_range("PPOConfig.walkers", self.walkers))
        NavigatorConfig(movers=self.movers)  # names the allowed sources
        if not self.robots:
            raise ConfigError("PPOConfig.robots needs at least one robot profile")
        for robot in self.robots:
            robot_profile(robot)
        realism_profile(self.realism)


def preset(name: str, config: str | Path | None = None) -> PPOConfig:
    """A shipped preset (`navlearn/data/presets/ppo/`: tiny, quick, paper) or a YAML file, with
    the YAML file `config` laid over it."""
    return load_preset(PPOConfig, "ppo", name, config)


class SoftMaskPolicy(ActorCriticPolicy):
    """Actor = SelectorMLP (logits z~ with the soft validity mask), critic = a separate MLP."""

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        selector: dict[str, Any] | None = None,
        critic_hidden: tuple[int, ...] = (128, 128),
        **kwargs: Any,
    ) -> None:
        self.selector_config = SelectorConfig(**(selector or {}))
        self.critic_hidden = tuple(critic_hidden)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        self.actor = SelectorMLP(self.selector_config)
        self.critic = nn.Sequential(*create_mlp(self.selector_config.obs_size, 1, list(self.critic_hidden), nn.Tanh))
        self.action_dist = CategoricalDistribution(self.selector_config.n_candidates)
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(selector={**asdict(self.selector_config), "hidden": list(self.selector_config.hidden)})
        data.update(critic_hidden=self.critic_hidden)
        return data

    def _dist(self, obs: torch.Tensor) -> CategoricalDistribution:
        return cast(CategoricalDistribution, self.action_dist.proba_distribution(action_logits=self.actor(obs.float())))

    def _value(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.float()
        return self.critic((x - self.actor.mean) / self.actor.std)

    def forward(
        self, obs: torch.Tensor, deterministic: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        dist = self._dist(obs)
        actions = dist.get_actions(deterministic=deterministic)
        return actions, self._value(obs), dist.log_prob(actions)

    def evaluate_actions(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, Any]:  # type: ignore[override]
        dist = self._dist(obs)
        return self._value(obs), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: torch.Tensor) -> CategoricalDistribution:  # type: ignore[override]
        return self._dist(obs)

    def predict_values(self, obs: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        return self._value(obs)


def validation_return(model: SelectorMLP, config: PPOConfig) -> dict[str, float]:
    """Deterministic (argmax z~ + shield; argmax z~ when nothing is valid) return and success rate
    over the first `eval_episodes` BC validation maps."""
    selector = NumpySelector.from_model(model)
    returns, successes = [], []
    for i in range(config.eval_episodes):
        seed = SPLIT_SEED_BASE["val"] + i
        robot = config.robots[(i // len(FAMILIES)) % len(config.robots)]  # as BC: every robot on both families
        scenario = random_scenario(FAMILIES[i % len(FAMILIES)], seed, n_obstacles=config.n_obstacles, robot=robot)
        scenario = with_walker_count(scenario, config.walkers, seed, config.react_to_robot, config.distracted)
        env = DWASelectEnv(scenario, reward=config.reward, dwa=config.dwa, movers=config.movers, realism=config.realism)
        obs, info = env.reset(seed=seed)
        total, done, outcome = 0.0, False, None
        while not done:
            z = selector.adjusted(obs)
            index, _ = shield(z, info["valid"])
            obs, reward, terminated, truncated, info = env.step(np.int64(index if index >= 0 else int(np.argmax(z))))
            total += reward
            done, outcome = terminated or truncated, info["outcome"]
        returns.append(total)
        successes.append(outcome == "success")
    return {"val_return": float(np.mean(returns)), "val_success": float(np.mean(successes))}


@on_one_torch_thread
def train(
    config: PPOConfig,
    bc_model: str | Path,
    out: str | Path,
    data: str | Path | None = None,
    progress: bool = True,
    command: str = "",
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Fine-tune the BC model file `bc_model`; writes metrics.csv, validation.csv, last.zip,
    best.pt and summary.json in `out`; returns the summary with Table VI's metrics of best.pt on
    the BC run folder `data` (default: the folder of `bc_model`). The environments step in
    `executor.vec_env` (default: all in this process, a DummyVecEnv)."""
    out = check_folder(out, "train ppo")  # before the BC model and data are read (a BC run's folder?)
    bc, bc_card = load_model(bc_model)
    folder = Path(data) if data is not None else Path(bc_model).parent
    splits = {split: load_data(folder, split) for split in ("val", "meta")}  # Table VI's; read before training
    claim_folder(out, "train ppo")
    env_kwargs = {
        "n_obstacles": config.n_obstacles,
        "reward": config.reward,
        "scenario_seeds": PPO_SEEDS,
        "dwa": config.dwa,
        "walkers": config.walkers,
        "react_to_robot": config.react_to_robot,
        "distracted": config.distracted,
        "movers": config.movers,
        "robots": config.robots,
        "realism": config.realism,
    }
    vec_env_cls = executor.vec_env if executor else DummyVecEnv
    vec = make_vec_env(DWASelectEnv, config.n_envs, config.seed, env_kwargs=env_kwargs, vec_env_cls=vec_env_cls)  # type: ignore[arg-type]
    config_dict = config_key(config)
    bc_digest = file_digest(str(bc_model))
    last = out / "last.zip"
    meta_path = out / "run.json"
    agent = PPO(
        SoftMaskPolicy,
        vec,
        learning_rate=config.learning_rate,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        vf_coef=config.vf_coef,
        policy_kwargs={
            "selector": {**asdict(bc.config), "hidden": list(bc.config.hidden)},
            "critic_hidden": config.critic_hidden,
        },
        seed=config.seed,
        device="cpu",
    )
    metrics: list[dict[str, str]] = []

    def write_meta(best: dict[str, Any]) -> None:
        """run.json: what the run is (its config, the BC model's digest) and its best entry so far."""
        write_text(meta_path, json.dumps({"config": config_dict, "bc_model": bc_digest, "best": best}))

    if last.is_file():
        best = _resume(agent, last, meta_path, config_dict, bc_digest)
        metrics = _rows_until(out / "metrics.csv", "time/total_timesteps", agent.num_timesteps)
        kept = _rows_until(out / "validation.csv", "timesteps", agent.num_timesteps)
        _write_rows(out / "validation.csv", kept)
        if (row := _row_at(kept, agent.num_timesteps)) and _beats(row, best):  # killed after last.zip
            best = row
            save_model(out / "best.pt", agent.policy.actor, _card(bc_card, config, best, command))  # type: ignore[arg-type]
        if progress and agent.num_timesteps < config.timesteps:
            print(
                f"resuming {last} at {agent.num_timesteps} timesteps (its environments start anew: the rest "
                "is not what an uninterrupted run would have done)",
                file=sys.stderr,
            )
    else:
        agent.policy.actor.load_state_dict(bc.state_dict())  # type: ignore[union-attr]
        score = validation_return(bc, config)
        best = {"timesteps": 0, **score}
        save_model(out / "best.pt", bc, _card(bc_card, config, best, command))
        _write_rows(out / "validation.csv", [{"timesteps": "0", **{k: str(v) for k, v in score.items()}}])
        write_meta(best)
    save_yaml(config, out / "config.yaml")
    if agent.num_timesteps < config.timesteps:  # SB3's logger empties sb3/progress.csv
        formats = ["csv", "tensorboard"] if _has_tensorboard() else ["csv"]
        agent.set_logger(configure(str(out / "sb3"), formats))
    from tqdm import tqdm

    bar = tqdm(total=config.timesteps, initial=agent.num_timesteps, desc="ppo", unit="step", disable=not progress)
    while agent.num_timesteps < config.timesteps:
        chunk = min(config.eval_every, config.timesteps - agent.num_timesteps)
        agent.learn(chunk, reset_num_timesteps=False, callback=_Progress(bar))
        agent.logger.record("time/total_timesteps", agent.num_timesteps)
        agent.logger.dump(agent.num_timesteps)  # the chunk's last update's losses (`_iteration_rows`)
        actor: SelectorMLP = agent.policy.actor  # type: ignore[assignment]
        score = validation_return(actor, config)
        with open(out / "validation.csv", "a", newline="") as fh:
            csv.writer(fh).writerow([agent.num_timesteps, *score.values()])
        _write_rows(out / "metrics.csv", metrics + _iteration_rows(_rows_until(out / "sb3" / "progress.csv", "", 0)))
        with atomic_path(last, suffix=".zip") as tmp:  # a full disk names last.zip
            agent.save(tmp)
        if _beats(score, best):
            best = {"timesteps": agent.num_timesteps, **score}
            save_model(out / "best.pt", actor, _card(bc_card, config, best, command))
        write_meta(best)
    bar.close()
    vec.close()
    return finish_summary(out, best, splits)


def _resume(agent: PPO, last: Path, meta_path: Path, config_dict: dict[str, Any], bc_digest: str) -> dict[str, Any]:
    """Load last.zip's tensors into `agent` and its counters (the zip's JSON "data" member);
    returns the best validation entry of run.json. Only the zip's .pth members are unpickled,
    with weights_only=True (SB3's `set_parameters`), and its "data" member is read as JSON only:
    the pickled objects in it, which `PPO.load` would unpickle, never are."""
    try:
        meta = json.loads(inputs.read_text(meta_path))
        best, config = meta["best"], meta["config"]
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        raise InputError(
            f"{meta_path}: missing or unreadable (it goes with {last}); delete both to start over"
        ) from None
    if _with_defaults(config) != config_dict:
        raise ConfigError(f"{last} was trained with another config; use a new folder")
    if "bc_model" not in meta:
        raise ConfigError(f"{meta_path} is from an older navlearn, whose runs resume differently; use a new folder")
    if meta["bc_model"] != bc_digest:
        raise ConfigError(f"{last} was fine-tuned from another BC model than this --bc-model; use a new folder")
    try:
        inputs.check_zip_members(last, MAX_CHECKPOINT_BYTES)  # SB3 deflates its members
        with zipfile.ZipFile(last) as archive:
            data = json.loads(archive.read("data"))
        counters = int(data["num_timesteps"]), int(data["_n_updates"])
        agent.set_parameters(str(last), exact_match=True, device="cpu")
    except Exception:  # a truncated, foreign or crafted file (weights_only refuses objects)
        raise InputError(
            f"{last}: cannot read the checkpoint (not a navlearn PPO run's); delete it to start over"
        ) from None
    agent.num_timesteps, agent._n_updates = counters
    return cast(dict[str, Any], best)


def _with_defaults(config: Any) -> Any:
    """A run.json config with the fields a later navlearn added at their defaults (a run begun
    before `RewardConfig.progress_on` resumes), as JSON; itself if it is no PPOConfig."""
    try:
        return json.loads(json.dumps(asdict(from_dict(PPOConfig, config))))
    except (ConfigError, TypeError, ValueError):
        return config


def _rows_until(path: Path, key: str, timesteps: int) -> list[dict[str, str]]:
    """The rows of a CSV file (none if there is none), those whose `key` column exceeds
    `timesteps` left out (with `key` "", all)."""
    if not path.is_file():
        return []
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (csv.Error, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: damaged ({exc}); delete it to start its rows anew") from None
    return [r for r in rows if not key or (r.get(key) or "0").isdigit() and int(r.get(key) or 0) <= timesteps]


def _iteration_rows(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """SB3's progress rows as one row per PPO iteration: SB3 writes an iteration's rollout
    statistics before its update, whose train/* losses land in the next row (the chunk's last
    update in a row of its own, dumped after `learn`); each row's losses move to the row before
    when that row has none, and a row left with nothing but its timesteps goes."""
    merged: list[dict[str, str]] = []
    for row in rows:
        losses = {k: v for k, v in row.items() if k.startswith("train/") and v != ""}
        if losses and merged and not any(merged[-1].get(k) for k in losses):
            merged[-1] = {**merged[-1], **losses}
            row = {k: ("" if k in losses else v) for k, v in row.items()}
            if not any(v for k, v in row.items() if k != "time/total_timesteps"):
                continue
        merged.append(row)
    return merged


def _beats(score: dict[str, Any], best: dict[str, Any]) -> bool:
    """Whether a validation score is better than the best so far: success first, then return."""
    return (float(score["val_success"]), float(score["val_return"])) > (best["val_success"], best["val_return"])


def _row_at(rows: list[dict[str, str]], timesteps: int) -> dict[str, Any] | None:
    """The validation row of `timesteps` as a best entry, or None."""
    for r in rows:
        if r.get("timesteps") == str(timesteps):
            try:
                return {"timesteps": timesteps, **{k: float(r[k]) for k in ("val_return", "val_success")}}
            except (KeyError, TypeError, ValueError):  # a damaged row: run.json's best stands
                return None
    return None


def _write_rows(path: Path, rows: list[dict[str, str]]) -> None:
    """A CSV file of `rows` (the union of their columns, sorted: SB3 orders progress.csv's by a
    set, differently in each process), atomically."""
    columns = sorted({k for r in rows for k in r})
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns)
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, text.getvalue())


class _Progress(BaseCallback):
    """Advances a tqdm bar by the timesteps of each rollout."""

    def __init__(self, bar: Any) -> None:
        super().__init__()
        self.bar = bar

    def _on_step(self) -> bool:
        self.bar.update(self.model.num_timesteps - self.bar.n)
        return True


def finish_summary(out: Path, best: dict[str, Any], splits: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Table VI's metrics of out/best.pt on the BC run's val and meta splits (`load_data`),
    written into its card and summary.json."""
    model, card = load_model(out / "best.pt")
    table = {split: offline_metrics(model, arrays) for split, arrays in splits.items()}
    card["metrics"] = {"best": best, **table}
    save_model(out / "best.pt", model, card)
    summary = {"best": best, **table}
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _has_tensorboard() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


def _card(bc_card: dict[str, Any], config: PPOConfig, best: dict[str, Any], command: str) -> dict[str, Any]:
    """The model card of a PPO-refined model."""
    return {
        "method": "PPO fine-tuning of the BC model under the soft validity mask (navlearn.train.ppo)",
        "command": command,
        "config": json.loads(json.dumps(asdict(config))),
        "data": {"env": "navlearn/DWASelect-v0", "scenario_seeds": f"{PPO_SEEDS[0]}..{PPO_SEEDS[1] - 1}"},
        "bc": {k: bc_card.get(k) for k in ("command", "data", "metrics")},
        "metrics": {"best": best},
    }
