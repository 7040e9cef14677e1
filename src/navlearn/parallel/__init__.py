"""Where a job's independent tasks run: processes on this machine (the default) or a Ray cluster.

`make_executor("local" | "ray", workers, address)` gives an `Executor`; its `map` runs a
picklable function over items and yields (index, result) as tasks finish, and its `vec_env`
builds the stable-baselines3 VecEnv of PPO's environments. Ray is imported only by
`navlearn.parallel.ray_cluster` and `navlearn.parallel.ray_vec_env`, and only when asked for.
"""

from navlearn.parallel.base import (
    Executor,
    LocalExecutor,
    TaskFailure,
    TasksFailed,
    check_executor_options,
    make_executor,
)

__all__ = ["Executor", "LocalExecutor", "TaskFailure", "TasksFailed", "check_executor_options", "make_executor"]
