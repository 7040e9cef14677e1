"""PPO's environments as Ray actors behind a stable-baselines3 VecEnv.

The n environments are split into `workers` contiguous groups, one Ray actor (one CPU) per group;
each actor steps its environments in turn, with SubprocVecEnv's semantics (auto-reset on done, the
final observation in info["terminal_observation"], seeds and options used at the next reset
only). The PPO update stays in the driver. Each environment keeps its own seeded RNG, so the
rollouts, and the learning curve, are the ones of DummyVecEnv for the same seed. An actor holds
environment state that cannot be replayed, so it is not restarted: a lost actor fails the run
(`WorkerError`), which resumes from its last checkpoint (`navlearn train ppo` writes last.zip
every chunk). Each actor holds one CPU for the whole run, so there are at most as many actors as
the cluster has CPUs (more would wait for a CPU for ever); the results do not depend on their number.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from navlearn.errors import ConfigError, WorkerError, first_line
from navlearn.parallel.ray_cluster import import_ray


class EnvGroup:
    """A Ray actor's environments (made from their constructors in the actor)."""

    def __init__(self, env_fns: Sequence[Callable[[], Any]]) -> None:
        self.envs = [fn() for fn in env_fns]
        self.reset_infos: list[dict[str, Any]] = [{} for _ in self.envs]
        """Each environment's info of its last reset (sent with every step, as SB3's VecEnvs keep it)."""

    def spaces(self) -> tuple[Any, Any]:
        """The first environment's observation and action spaces."""
        return self.envs[0].observation_space, self.envs[0].action_space

    def step(self, actions: Sequence[Any]) -> list[tuple[Any, float, bool, dict[str, Any], dict[str, Any]]]:
        """Step every environment: (obs, reward, done, info, reset_info), reset when done."""
        out = []
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            obs, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if done:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            out.append((obs, reward, done, info, self.reset_infos[i]))
        return out

    def reset(self, seeds: Sequence[int | None], options: Sequence[dict[str, Any]]) -> list[tuple[Any, Any]]:
        """Reset every environment with its seed and options: (obs, reset_info)."""
        out = [
            env.reset(seed=seed, **({"options": opt} if opt else {}))
            for env, seed, opt in zip(self.envs, seeds, options, strict=True)
        ]
        self.reset_infos = [info for _, info in out]
        return out

    def call(self, local: Sequence[int], method: str, *args: Any, **kwargs: Any) -> list[Any]:
        """env.get_wrapper_attr(method)(*args, **kwargs) on the environments `local`."""
        return [self.envs[i].get_wrapper_attr(method)(*args, **kwargs) for i in local]

    def get_attr(self, local: Sequence[int], name: str) -> list[Any]:
        """An attribute of the environments `local`."""
        return [self.envs[i].get_wrapper_attr(name) for i in local]

    def set_attr(self, local: Sequence[int], name: str, value: Any) -> None:
        """Set an attribute of the environments `local`."""
        for i in local:
            setattr(self.envs[i], name, value)

    def wrapped(self, local: Sequence[int], wrapper: type) -> list[bool]:
        """Whether each of the environments `local` is wrapped in `wrapper`."""
        return [is_wrapped(self.envs[i], wrapper) for i in local]

    def close(self) -> None:
        """Close every environment."""
        for env in self.envs:
            env.close()


class RayVecEnv(VecEnv):
    """n environments over `workers` Ray actors (observations: one Box, stacked)."""

    def __init__(self, env_fns: list[Callable[[], Any]], workers: int) -> None:
        if workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {workers}")
        self.ray = import_ray()
        cpus = max(1, int(self.ray.cluster_resources().get("CPU", 1)))
        bounds = np.linspace(0, len(env_fns), min(workers, len(env_fns), cpus) + 1).round().astype(int)
        self.groups = [range(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        actor = self.ray.remote(num_cpus=1)(EnvGroup)
        self.actors = [actor.remote([env_fns[i] for i in group]) for group in self.groups]
        self.pending: list[Any] = []
        observation_space, action_space = self._get(self.actors[0].spaces.remote())
        super().__init__(len(env_fns), observation_space, action_space)

    def step_async(self, actions: np.ndarray) -> None:
        self.pending = [a.step.remote([actions[i] for i in g]) for a, g in zip(self.actors, self.groups, strict=True)]

    def step_wait(self) -> VecEnvStepReturn:
        results = [r for group in self._get(self.pending) for r in group]
        self.pending = []
        obs, rewards, dones, infos, self.reset_infos = zip(*results, strict=True)  # type: ignore[assignment]
        return np.stack(obs), np.array(rewards, np.float32), np.array(dones, bool), list(infos)  # DummyVecEnv's dtypes

    def reset(self) -> VecEnvObs:
        refs = [
            a.reset.remote([self._seeds[i] for i in g], [self._options[i] for i in g])
            for a, g in zip(self.actors, self.groups, strict=True)
        ]
        obs, self.reset_infos = zip(*[r for group in self._get(refs) for r in group], strict=True)  # type: ignore[assignment]
        self._reset_seeds()
        self._reset_options()
        return np.stack(obs)

    def _targets(self, indices: VecEnvIndices) -> Iterable[tuple[Any, list[int]]]:
        """(actor, its local indices) for the environments `indices`, actor by actor."""
        wanted = list(self._get_indices(indices))
        for actor, group in zip(self.actors, self.groups, strict=True):
            local = [i - group.start for i in wanted if i in group]
            if local:
                yield actor, local

    def _get(self, refs: Any) -> Any:
        """ray.get, a lost actor (its process killed, its node gone) as a WorkerError."""
        try:
            return self.ray.get(refs)
        except self.ray.exceptions.RayActorError as exc:
            raise WorkerError(
                f"a Ray environment actor was lost ({type(exc).__name__}: {first_line(exc)[:200]}); "
                "run the command again to resume from the last checkpoint"
            ) from None

    def _gather(self, refs: list[Any]) -> list[Any]:
        return [v for part in self._get(refs) for v in part]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._gather([a.get_attr.remote(local, attr_name) for a, local in self._targets(indices)])

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._get([a.set_attr.remote(local, attr_name, value) for a, local in self._targets(indices)])

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        refs = [a.call.remote(local, method_name, *method_args, **kwargs) for a, local in self._targets(indices)]
        return self._gather(refs)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return self._gather([a.wrapped.remote(local, wrapper_class) for a, local in self._targets(indices)])

    def close(self) -> None:
        if self.actors:
            with contextlib.suppress(self.ray.exceptions.RayActorError):  # a lost actor has nothing to close
                self.ray.get([a.close.remote() for a in self.actors])
            for actor in self.actors:
                self.ray.kill(actor)
            self.actors = []
