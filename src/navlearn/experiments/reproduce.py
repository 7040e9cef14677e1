"""`navlearn reproduce`: the paper's whole pipeline in stages, each resumable, then one report.

Stages, in order, each in its own folder of `out`:

1. `global_data`  the A* expert dataset (`planning.neural.dataset`)
2. `global_train` the fast neural global planner (`train.global_planner`)
3. `global_eval`  Tables I-V: the training's Table I, paired trials against A* on generated test
                  maps of both families (the planner's defaults and the paper's rollout; the model
                  exported to ONNX and run in onnxruntime, as the shipped one), the dataset's test
                  episodes, two examples with figures
4. `bc`           behaviour cloning of the learned DWA (`train.bc`; its data collection included)
5. `ppo`          PPO fine-tuning of the BC model (`train.ppo`)
6. `local_eval`   Tables VI-VIII: offline accuracy, and closed-loop suites for DWA, BC and PPO
7. the report     report.html (figures embedded) and report.md, with the paper's numbers beside

A finished stage writes `stage.json` (its config); a later run skips it when the config matches
and refuses a folder made with another config. An interrupted stage resumes, as each underlying
step does (dataset shards, training checkpoints, suite runs). Presets: `tiny` (a couple of
minutes, for tests), `quick` (under an hour on a 2-core CPU: the shipped models' settings) and
`paper` (the paper's data sizes, S = 192).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from navlearn import inputs
from navlearn.atomic import write_text
from navlearn.config import MAX_SEED, check_range, save_yaml, to_dict
from navlearn.errors import ConfigError
from navlearn.parallel import Executor, LocalExecutor
from navlearn.paths import claim_folder
from navlearn.planning.neural import dataset
from navlearn.presets import load_preset
from navlearn.registry import SUITES
from navlearn.train import bc, ppo
from navlearn.train.global_planner import TrainConfig


@dataclass(frozen=True)
class ReproducePreset:
    """What each stage runs."""

    global_data: str
    """Expert dataset preset (`navlearn.planning.neural.dataset.preset`: a name or a YAML file)."""
    global_train: TrainConfig
    """Neural planner training (`navlearn.train.global_planner.TrainConfig`)."""
    global_maps: int
    """Generated test maps per family in the paired trials."""
    global_pairs: int
    """Start-goal pairs per map."""
    bc: str
    """BC preset (`navlearn.train.bc.preset`)."""
    ppo: str
    """PPO preset (`navlearn.train.ppo.preset`)."""
    local_runs: int
    """Runs per closed-loop scenario."""
    suites: tuple[str, ...] = ("static", "obstacle")
    """Closed-loop suites of the last stage (registry names)."""
    seed: int = 0
    """Seed of every stage [-]."""

    def __post_init__(self) -> None:  # checked before any stage runs, not when the last one starts
        for name in ("global_maps", "global_pairs", "local_runs"):
            check_range("ReproducePreset", name, getattr(self, name), 1)
        check_range("ReproducePreset", "seed", self.seed, 0, MAX_SEED)
        if unknown := [s for s in self.suites if s not in SUITES.names()]:
            raise ConfigError(f"ReproducePreset.suites: unknown {unknown}; suites: {', '.join(SUITES.names())}")


PAPER_NUMBERS = {
    "I": "best (epoch 19): val. loss 0.5943, action acc. 85.77%, rollout SR 91.94%; final (epoch 25): 0.6204, "
    "84.67%, 85.83%",
    "II": "average runtime over 100 paired trials: A* 67.962 ms, Neural A* (GPU) 80.784 ms, Neural A* (CPU) 12643 ms",
    "III": "path-length win rate: open A* 40% / neural 60%; obstacle-rich A* 33% / neural 67%",
    "IV": "runtime win rate: open A* 72% / neural 28%; obstacle-rich A* 46% / neural 54%",
    "V": "example 1: path 5.149 / 5.110 m, time 59.695 / 63.634 ms (A* / neural); example 2: 5.797 / 5.651 m, "
    "87.205 / 73.907 ms",
    "VI": "BC: accuracy 0.4233, loss 2.0025, Meta Val. Acc. 0.3919; PPO-refined: 0.5287, 1.6013, 0.4721",
    "VII": "static: learned / DWA path 6.2404 / 6.3721 m, time 36.0171 / 31.8045 s, tracking RMSE 0.0633 / "
    "0.1044 m, RMS jerk lin 0.8230 / 1.7673, ang 2.8796 / 3.0971; obstacle: path 8.1256 / 8.3947 m, time "
    "43.0041 / 42.6190 s, RMSE 0.2363 / 0.2165 m, jerk lin 1.5157 / 1.5258, ang 4.8440 / 6.1474",
    "VIII": "10 runs: success 100 / 100%, path 6.5423 / 6.6391 m, time 36.088 / 31.339 s, final goal error "
    "0.1763 / 0.2983 m, avg. speed 0.1945 / 0.2190 m/s, jerk lin 4.3950 / 4.9028, ang 14.6430 / 16.2486",
}
"""The paper's own results (learned / conventional where two are given), quoted in the report."""


def stage(out: Path, name: str, config: dict[str, Any], run: Callable[[Path], None]) -> tuple[Path, bool]:
    """Run stage `name` in out/name unless its stage.json holds the same config; returns (its
    folder, whether it ran). A stage.json that is no JSON mapping (damaged by hand or a copy) is
    a stage not finished: it runs again, resuming from what its steps wrote."""
    folder = out / name
    stamp = folder / "stage.json"
    config = json.loads(json.dumps(config))
    if stamp.is_file() and isinstance(done := _read_stamp(stamp), dict):
        if done.get("config") != config:
            raise ConfigError(f"{folder} was made with another config; use another --out or delete the folder")
        return folder, False
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    run(folder)
    write_text(stamp, json.dumps({"config": config, "seconds": time.perf_counter() - t0}, indent=1))
    return folder, True


def _read_stamp(stamp: Path) -> object:
    """A stage.json's contents, or None when it is not readable JSON."""
    try:
        return json.loads(inputs.read_text(stamp))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return None


def preset(name: str, config: str | Path | None = None) -> ReproducePreset:
    """A shipped preset (`navlearn/data/presets/reproduce/`: tiny, quick, paper; `quick` trains
    with the settings of the shipped models, their model cards) or a YAML file, with the YAML file
    `config` laid over it."""
    return load_preset(ReproducePreset, "reproduce", name, config)


def reproduce(
    preset_name: str,
    out: Path,
    workers: int = 1,
    progress: bool = True,
    config: str | Path | None = None,
    executor: Executor | None = None,
) -> Path:
    """Run (or finish) every stage of the preset (with `config` laid over it) and write the
    report; returns the report's HTML path. The resolved preset goes to out/config.yaml. The
    dataset's shards, the paired maps, the teacher's episodes, PPO's environments and the suites'
    runs go over `executor` (default: `workers` local processes)."""
    from tqdm import tqdm

    p = preset(preset_name, config)
    ex = executor or LocalExecutor(workers)
    claim_folder(out, "reproduce")  # another command's run, or a file, fails here, before any stage
    steps: list[tuple[str, dict[str, Any], Callable[[Path], None]]] = [
        (
            "global_data",
            {"config": to_dict(dataset.preset(p.global_data))},
            lambda f: _global_data(p, f, ex, progress),
        ),
        ("global_train", {"config": asdict(p.global_train)}, lambda f: _global_train(p, out, f, progress)),
        (
            "global_eval",
            {"maps": p.global_maps, "pairs": p.global_pairs, "seed": p.seed},
            lambda f: _global_eval(p, out, f, ex),
        ),
        ("bc", {"config": to_dict(bc.preset(p.bc)), "seed": p.seed}, lambda f: _bc(p, f, ex, progress)),
        ("ppo", {"config": to_dict(ppo.preset(p.ppo)), "seed": p.seed}, lambda f: _ppo(p, out, f, ex, progress)),
        (
            "local_eval",
            {"runs": p.local_runs, "suites": list(p.suites), "seed": p.seed},
            lambda f: _local_eval(p, out, f, ex, progress),
        ),
    ]
    bar = tqdm(steps, desc=f"reproduce {preset_name}", unit="stage", disable=not progress)
    for name, key, run in bar:
        bar.set_postfix_str(name)
        folder, ran = stage(out, name, key, run)
        tqdm.write(f"{name}: {'done' if ran else 'already done, skipped'} ({folder})")
    save_yaml(p, out / "config.yaml")  # once every stage holds it (a refused folder keeps its own)
    return _report(preset_name, out)


def _global_data(p: ReproducePreset, folder: Path, executor: Executor, progress: bool) -> None:
    from navlearn.planning.neural.dataset import generate_dataset

    generate_dataset(dataset.preset(p.global_data), folder, progress=progress, executor=executor)


def _global_train(p: ReproducePreset, out: Path, folder: Path, progress: bool) -> None:
    from navlearn.train.global_planner import train

    train(p.global_train, out / "global_data", folder, progress=progress)


def _global_eval(p: ReproducePreset, out: Path, folder: Path, executor: Executor) -> None:
    from navlearn.evaluation.global_planners import run_pairs, split_rollout_success, summarise, write_global_outputs
    from navlearn.maps import Costmap, MapGenConfig, generate_map
    from navlearn.planning.neural.dataset import SPLIT_MAP_SEED_BASE
    from navlearn.planning.neural.deploy import export_onnx
    from navlearn.registry import make_global_planner

    model = export_onnx(out / "global_train" / "best.pt", folder / "neural_global.onnx")  # deployed as shipped
    planners = {
        "astar": make_global_planner("astar"),
        "neural": make_global_planner("neural", model),
        "neural (paper rollout)": make_global_planner("neural_paper_rollout", model),
    }
    results: dict[str, Any] = {}
    base = SPLIT_MAP_SEED_BASE["test"] + 500_000 + p.seed * 1000
    for family in ("open", "obstacle_rich"):
        grids = [generate_map(MapGenConfig.for_family(family), base + i) for i in range(p.global_maps)]
        costmaps = [Costmap.from_grid(g, robot_radius=0.105) for g in grids]
        records = run_pairs(costmaps, planners, p.global_pairs, p.seed, executor=executor)
        results[family] = summarise(records)
        write_global_outputs(folder / family, f"{family} test maps", costmaps, records)
    data = out / "global_data"
    results["test_split"] = {
        name: split_rollout_success(planners[name], data, "test") for name in ("neural", "neural (paper rollout)")
    }
    write_text(folder / "results.json", json.dumps(results, indent=1))


def _bc(p: ReproducePreset, folder: Path, executor: Executor, progress: bool) -> None:
    from navlearn.train.common import with_overrides

    config = with_overrides(bc.preset(p.bc), seed=p.seed)
    bc.train(config, folder, progress=progress, command="navlearn reproduce", executor=executor)


def _ppo(p: ReproducePreset, out: Path, folder: Path, executor: Executor, progress: bool) -> None:
    from navlearn.train.common import with_overrides

    config = with_overrides(ppo.preset(p.ppo), seed=p.seed)
    bc_model = out / "bc" / "best.pt"
    ppo.train(config, bc_model, folder, progress=progress, command="navlearn reproduce", executor=executor)


def _local_eval(p: ReproducePreset, out: Path, folder: Path, executor: Executor, progress: bool) -> None:
    from navlearn.control.learned.model import load_model
    from navlearn.evaluation.records import aggregate
    from navlearn.evaluation.report import write_figures, write_outputs
    from navlearn.evaluation.runner import build_trials, run_suite, scenario_for
    from navlearn.train.bc import load_data, offline_metrics

    models = {"bc": str(out / "bc" / "best.pt"), "ppo": str(out / "ppo" / "best.pt")}
    splits = {split: load_data(out / "bc", split) for split in ("val", "meta")}
    offline = {
        name: {split: offline_metrics(load_model(path)[0], arrays) for split, arrays in splits.items()}
        for name, path in models.items()
    }
    write_text(folder / "table_vi.json", json.dumps(offline, indent=1))
    for suite in p.suites:
        trials = build_trials(suite, ["dwa", "bc", "ppo"], p.local_runs, p.seed, models=models)
        results = run_suite(trials, folder / suite, progress=progress, executor=executor)
        write_outputs(folder / suite, suite, results, aggregate(results))
        first_key = trials[0].key
        write_figures(folder / suite, scenario_for(trials[0]), [r for r in results if r.key == first_key])


def _report(preset_name: str, out: Path) -> Path:
    """report.html and report.md from the stages' outputs."""
    from navlearn.evaluation import global_planners as gp
    from navlearn.evaluation.report import metric_definitions
    from navlearn.evaluation.tables import table_vi
    from navlearn.report import Section, definitions_table, run_meta, write_report

    global_eval = json.loads((out / "global_eval" / "results.json").read_text())
    split = global_eval["test_split"]
    models = (
        "The models are this run's own: the neural planner trained in `global_train` (exported to "
        "`global_eval/neural_global.onnx`), the learned DWA's `bc/best.pt` and `ppo/best.pt`, not the shipped ones."
    )
    if preset_name == "tiny":  # a smoke test: trained for seconds on a handful of maps
        models += (
            " **`tiny` is a smoke test of the pipeline**: its networks train for seconds on a few maps, so "
            "its numbers say nothing about the method (the neural planner's search finds a path in any "
            "connected window whatever the network, and a few hundred PPO steps change nothing). Run "
            "`--preset quick` (the shipped models' settings) or `paper` for numbers."
        )
    sections = [
        Section("What ran", models + "\n"),
        Section(
            "Table I: validation (fast variant)",
            (out / "global_train" / "table_i.md").read_text()
            + "\n"
            + "Test episodes (held-out maps): rollout success "
            + ", ".join(f"{name} {100 * s['success_rate']:.1f}%" for name, s in split.items())
            + f".\n\nPaper: {PAPER_NUMBERS['I']}.\n",
        ),
        *(
            Section(
                f"Tables II-IV: paired with A*, {family} test maps",
                gp.results_table(f"{family} test maps", global_eval[family])
                + f"\nPaper: {PAPER_NUMBERS['II']}. {PAPER_NUMBERS['III']}. {PAPER_NUMBERS['IV']}.\n",
            )
            for family in ("open", "obstacle_rich")
        ),
        Section(
            "Table V: two examples (A* red, neural blue)",
            (out / "global_eval" / "obstacle_rich" / "examples.md").read_text() + f"\nPaper: {PAPER_NUMBERS['V']}.\n",
            sorted((out / "global_eval" / "obstacle_rich").glob("example_*.png")),
        ),
        Section(
            "Table VI: learned DWA offline",
            table_vi(json.loads((out / "local_eval" / "table_vi.json").read_text()))
            + f"\n\nPaper: {PAPER_NUMBERS['VI']}.\n",
        ),
    ]
    suites = json.loads((out / "local_eval" / "stage.json").read_text())["config"]["suites"]
    for suite in suites:
        folder = out / "local_eval" / suite
        sections.append(
            Section(
                f"Tables VII-VIII: {suite} suite",
                (folder / "table.md").read_text() + f"\nPaper: {PAPER_NUMBERS['VII']}. {PAPER_NUMBERS['VIII']}.\n",
                sorted(folder.glob("*.png")),
            )
        )
    sections.append(
        Section(
            "Metric definitions",
            definitions_table(metric_definitions(*suites))
            + "\n"
            + definitions_table(gp.METRIC_DEFINITIONS, header="Column")
            + "\nTable I's rollout success and the test-episode rates: share of episodes whose rollout reaches "
            "the goal on the episode's coarse window; Table VI: see the learned DWA's model card.\n",
        )
    )
    meta = {**run_meta(f"navlearn reproduce --preset {preset_name} --out {out}"), "preset": preset_name, "seed": "0"}
    html, _ = write_report(out, f"navlearn reproduce: preset {preset_name}", sections, meta)
    return html
