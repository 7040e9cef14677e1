from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.errors import ConfigError, NavlearnError
from navlearn.maps import Costmap, GridMap, generate_map
from navlearn.planning import PlanStatus
from navlearn.planning.base import DIRECTIONS
from navlearn.planning.neural.dataset import generate_dataset, load_split, preset
from navlearn.planning.neural.encoding import EncodingConfig, Window, coarse_costs, make_window, map_window
from navlearn.planning.neural.model import NO_MOVE, ModelConfig, build_model
from navlearn.planning.neural.planner import NeuralPlanner, RolloutResult, _connected, open_ends
from navlearn.train.global_planner import ExpertTensors, TrainConfig, train

TINY_MODEL = ModelConfig(variant="fast", size=32, width=8)
HEADING_MODEL = replace(TINY_MODEL, heading=True)


def _tiny(config: ModelConfig, seed: int):  # type: ignore[no-untyped-def]
    """A random tiny network; with `heading`, a random (not the initial zero) heading table."""
    torch.manual_seed(seed)
    model = build_model(config).eval()
    if config.heading:
        torch.nn.init.normal_(model.heading.weight)  # type: ignore[union-attr]
    return model


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("expert")
    generate_dataset(preset("tiny"), out, progress=False)
    return out


@pytest.mark.parametrize("variant", ["paper", "fast"])
def test_tiny_model_loss_falls_on_a_fixed_batch(data: Path, variant: str):
    torch.manual_seed(0)
    tensors = ExpertTensors(load_split(data, "train"), augment=False, seed=0)
    x, a, m = (torch.stack([torch.as_tensor(tensors[i][j]) for i in range(32)]) for j in range(3))
    model = build_model(ModelConfig(variant=variant, size=32, width=8))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(30):
        logits, path = model(x)
        loss = torch.nn.functional.cross_entropy(
            logits, a
        ) + 0.5 * torch.nn.functional.binary_cross_entropy_with_logits(path, m)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.6 * losses[0]


def test_training_writes_metrics_checkpoints_and_resumes(data: Path, tmp_path: Path):
    cfg = TrainConfig(model=TINY_MODEL, epochs=1, batch_size=32, rollout_episodes=2)
    train(cfg, data, tmp_path, progress=False)
    assert (tmp_path / "best.pt").is_file() and (tmp_path / "last.pt").is_file()
    train(TrainConfig(model=TINY_MODEL, epochs=2, batch_size=32, rollout_episodes=2), data, tmp_path, progress=False)
    rows = (tmp_path / "metrics.csv").read_text().splitlines()
    assert rows[0].startswith("epoch,train_loss") and [r.split(",")[0] for r in rows[1:]] == ["0", "1"]
    assert any((tmp_path / "tb").iterdir())  # TensorBoard scalars (tensorboard is in the learn extra)
    table = (tmp_path / "table_i.md").read_text()
    assert "| best |" in table and "| final | 1 |" in table
    with pytest.raises(ConfigError, match=r"has trained 2 epochs, more than --epochs 1; give --epochs 2 or more"):
        train(cfg, data, tmp_path, progress=False)  # it reported the 2-epoch run as this one, exit 0
    with pytest.raises(ConfigError, match="another config"):
        train(
            TrainConfig(model=TINY_MODEL, epochs=3, batch_size=16, rollout_episodes=2), data, tmp_path, progress=False
        )
    (tmp_path / "last.pt").write_bytes(b"truncated")
    with pytest.raises(NavlearnError, match="cannot read the checkpoint"):
        train(
            TrainConfig(model=TINY_MODEL, epochs=3, batch_size=32, rollout_episodes=2), data, tmp_path, progress=False
        )


def test_a_resumed_run_ends_as_one_never_interrupted(data: Path, tmp_path: Path):
    """Every random state the epochs draw from is in last.pt: shuffling, augmentation, the dense
    cells and, with the heading, the val split's entering moves."""

    def config(epochs: int) -> TrainConfig:
        return TrainConfig(model=HEADING_MODEL, epochs=epochs, batch_size=32, rollout_episodes=2, dense_cells=8)

    train(config(3), data, tmp_path / "whole", progress=False)
    train(config(1), data, tmp_path / "resumed", progress=False)
    with open(tmp_path / "resumed" / "metrics.csv", "a") as fh:
        fh.write("1,9,9,9,9\r\n")  # written after epoch 1 by a run killed before its checkpoint
    train(config(3), data, tmp_path / "resumed", progress=False)
    whole, resumed = (torch.load(tmp_path / d / "last.pt", weights_only=True) for d in ("whole", "resumed"))
    for name, tensor in whole["state_dict"].items():
        assert torch.equal(tensor, resumed["state_dict"][name]), name
    assert (tmp_path / "whole" / "metrics.csv").read_text() == (tmp_path / "resumed" / "metrics.csv").read_text()


def test_a_cosine_run_resumed_with_other_epochs_or_threads_is_refused(data: Path, tmp_path: Path):
    """The cosine schedule decays over `epochs`: a 6-epoch run extended to 12 was not a 12-epoch
    run though its config.yaml said so; the thread count changes the results too (a training
    review's findings)."""
    cfg = TrainConfig(model=TINY_MODEL, epochs=1, batch_size=32, rollout_episodes=2, cosine=True)
    train(cfg, data, tmp_path, progress=False)
    with pytest.raises(ConfigError, match="decays its learning rate over 1 epochs \\(--cosine\\).*give --epochs 1"):
        train(replace(cfg, epochs=2), data, tmp_path, progress=False)
    threads = torch.get_num_threads()
    torch.set_num_threads(threads + 1)
    try:
        with pytest.raises(ConfigError, match=f"trained on {threads} torch threads, this process has {threads + 1}"):
            train(cfg, data, tmp_path, progress=False)
    finally:
        torch.set_num_threads(threads)
    train(replace(cfg, cosine=False, epochs=1), data, tmp_path / "flat", progress=False)
    train(replace(cfg, cosine=False, epochs=2), data, tmp_path / "flat", progress=False)  # a constant rate may grow


def test_a_refused_init_names_what_to_give_and_leaves_no_folder(data: Path, tmp_path: Path):
    from navlearn.planning.neural.planner import shipped_model_path

    cfg = TrainConfig(model=TINY_MODEL, epochs=1, init=str(shipped_model_path()))  # S 64, width 16: not the tiny
    with pytest.raises(ConfigError, match="its size S is the dataset's; give the model's --variant, --width"):
        train(cfg, data, tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


def test_a_run_resumed_on_another_dataset_is_refused(data: Path, tmp_path: Path):
    other = tmp_path / "other"
    generate_dataset(replace(preset("tiny"), seed=1), other, progress=False)
    cfg = TrainConfig(model=TINY_MODEL, epochs=1, batch_size=32, rollout_episodes=2)
    train(cfg, data, tmp_path / "run", progress=False)
    with pytest.raises(ConfigError, match="was trained on another dataset than"):
        train(replace(cfg, epochs=2), other, tmp_path / "run", progress=False)


def test_rollouts_never_cross_an_occupied_cell():
    torch.manual_seed(1)
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), fallback=False, backtrack=4, tries=3)
    rng = np.random.default_rng(0)
    outcomes = []
    for seed in range(12):
        cm = Costmap.from_grid(generate_map("obstacle_rich" if seed % 2 else "open", seed), robot_radius=0.105)
        free = np.argwhere(cm.data < 253)
        start, goal = free[rng.integers(len(free), size=2)]
        result = planner.plan_cells(cm, start, goal)
        outcomes.append(result.status)
        if result.ok:
            assert (cm.data[result.cells[:, 0], result.cells[:, 1]] < 253).all()
            assert tuple(result.cells[0]) == tuple(start) and tuple(result.cells[-1]) == tuple(goal)
    assert PlanStatus.OK in outcomes or PlanStatus.NO_PATH in outcomes or PlanStatus.TIMEOUT in outcomes
    fallback = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), fallback=True)
    cm = Costmap.from_grid(generate_map("open", 3), robot_radius=0.105)
    free = np.argwhere(cm.data < 253)
    r = fallback.plan_cells(cm, free[0], free[-1])
    assert r.ok


def test_shortcut_is_never_costlier_and_stays_traversable():
    from navlearn.planning import AStarConfig, AStarPlanner, path_length_cells
    from navlearn.planning.neural.planner import _traversable, shortcut

    rng = np.random.default_rng(2)
    for seed in range(6):
        cm = Costmap.from_grid(generate_map("obstacle_rich", seed), robot_radius=0.105)
        free = np.argwhere(cm.data < 253)
        a, b = free[rng.integers(len(free), size=2)]
        path = AStarPlanner(AStarConfig(cost_weight=3, turn_weight=1)).plan_cells(cm, a, b)
        if not path.ok:
            continue
        for w in (0.0, 3.0):
            short = shortcut(cm.data, path.cells, w)
            assert _traversable(cm.data, short) and (np.abs(np.diff(short, axis=0)).max(axis=1) == 1).all()
            assert tuple(short[0]) == tuple(a) and tuple(short[-1]) == tuple(b)
            cost = AStarConfig(cost_weight=w, turn_weight=0.0).path_cost
            assert cost(cm.data, short) <= cost(cm.data, path.cells) + 1e-6
        assert path_length_cells(shortcut(cm.data, path.cells, 0.0)) <= path_length_cells(path.cells) + 1e-9


def test_episode_batches_give_the_per_sample_logits_and_the_loss_falls(data: Path):
    from navlearn.train.global_planner import ExpertEpisodes, batch_loss, collate_episodes

    torch.manual_seed(0)
    split = load_split(data, "train")
    model = build_model(TINY_MODEL).eval()
    episodes = ExpertEpisodes(split, False, 0, dense_cells=64)
    batch = collate_episodes([episodes[e] for e in (0, 1)])
    static, goal, mask, cells, actions, entered, index, dense, moves, dense_entered, dense_index = batch
    samples = ExpertTensors(split, augment=False, seed=0)
    rows = [i for i, (e, _, _) in enumerate(split.samples) if e in (0, 1)]
    assert len(rows) == len(actions)
    for row, move in zip(rows, entered.tolist(), strict=True):  # the expert's move into each path state
        e, kind, i = split.samples[row]
        path = split.episode_path(int(e))
        expected = NO_MOVE if kind or i == 0 else DIRECTIONS.tolist().index((path[i] - path[i - 1]).tolist())
        assert move == expected
    assert (dense_entered == NO_MOVE).all()  # random only for a model with `heading`
    with torch.no_grad():
        x = torch.stack([samples[i][0] for i in rows])
        per_sample = model(x)[0]
        assert torch.allclose(model.logits_at(model.encode(static, goal), cells, index), per_sample, atol=1e-5)
    assert [samples[i][1] for i in rows] == actions.tolist()
    assert len(dense) == 128 and (moves > 0).all() and dense_index.tolist() == [0] * 64 + [1] * 64
    model.train()
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(30):
        loss, _, _ = batch_loss(model, batch, 0.5, "cpu", lambda_dense=1.0)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.6 * losses[0]


def _numpy_head(model, static, goal_plane):  # type: ignore[no-untyped-def]
    features, w1, b1, w2, b2, e = model.rollout_arrays(static, goal_plane)
    padded = np.pad(features, ((0, 0), (1, 1), (1, 1)))  # the head's zero padding beyond the edge

    def logits(cell, entered=NO_MOVE):  # type: ignore[no-untyped-def]
        patch = padded[:, cell[0] : cell[0] + 3, cell[1] : cell[1] + 3].reshape(-1)
        return w2 @ np.maximum(w1 @ patch + b1 + e[:, entered], 0.0) + b2

    return logits


def test_head_arrays_equal_the_convolutional_action_head():
    model = _tiny(TINY_MODEL, 3)
    static, goal = torch.rand(1, 3, 32, 32), torch.zeros(1, 32, 32)
    goal[0, 5, 7] = 1
    with torch.no_grad():
        features = model.encode(static, goal)
        field = model.action_head(features)[0]
    read = _numpy_head(model, static[0].numpy(), goal[0].numpy())
    for cell in ([0, 0], [31, 31], [10, 20], [0, 31]):
        assert np.allclose(read(np.array(cell)), field[:, cell[0], cell[1]].numpy(), atol=1e-5)


def test_the_heading_table_changes_the_logits_as_logits_at_does():
    model = _tiny(HEADING_MODEL, 3)
    static, goal = torch.rand(1, 3, 32, 32), torch.zeros(1, 32, 32)
    goal[0, 5, 7] = 1
    read = _numpy_head(model, static[0].numpy(), goal[0].numpy())
    cells = torch.tensor([[10, 20]] * (NO_MOVE + 1))
    with torch.no_grad():
        torch_logits = model.logits_at(model.encode(static, goal), cells, torch.zeros(len(cells), dtype=torch.int64),
                                       torch.arange(NO_MOVE + 1)).numpy()  # fmt: skip
    for move in range(NO_MOVE + 1):
        assert np.allclose(read(np.array([10, 20]), move), torch_logits[move], atol=1e-5)
    assert not np.allclose(torch_logits[0], torch_logits[NO_MOVE])
    assert not build_model(HEADING_MODEL).heading.weight.any()  # type: ignore[union-attr]  # zero at the start


@pytest.mark.parametrize("config", [TINY_MODEL, HEADING_MODEL], ids=["plain", "heading"])
@pytest.mark.parametrize("backtrack", [0, 5])
def test_kernel_rollout_equals_the_python_loop(backtrack: int, config: ModelConfig):
    from navlearn.planning.neural.encoding import encode, static_channels
    from navlearn.planning.neural.planner import rollout, rollout_loop

    model = _tiny(config, 4)
    rng = np.random.default_rng(5)
    outcomes = set()
    for query in range(24):
        coarse = np.where(rng.random((32, 32)) < 0.15, 254, 0).astype(np.uint8)
        static = static_channels(coarse)
        free = np.argwhere(coarse == 0)
        start = free[rng.integers(len(free))]
        goal = free[np.argsort(np.abs(free - start).max(axis=1))[query % 6 + 1]]  # a few cells away
        horizon = 100 if query % 3 else 3
        fast = rollout(model, static, start, goal, horizon, backtrack=backtrack)
        blocked = static[0] > 0
        blocked[goal[0], goal[1]] = False
        slow = rollout_loop(
            _numpy_head(model, static, encode(static, start, goal)[4]), blocked, start, goal, horizon, backtrack
        )
        assert fast.status is slow.status and fast.backtracks == slow.backtracks
        assert np.array_equal(fast.cells, slow.cells)
        assert (np.abs(np.diff(fast.cells, axis=0)).max(axis=1) == 1).all() and not blocked[tuple(fast.cells.T)].any()
        outcomes.add(fast.status)
    assert len(outcomes) >= 2  # the loop is exercised on more than one kind of ending


def _search_in_python(logits, blocked, start, goal, budget):  # type: ignore[no-untyped-def]
    """`_kernels.policy_search` written plainly: Dijkstra on -log softmax over the valid moves."""
    import heapq

    from navlearn.planning.neural.planner import valid_moves

    s = blocked.shape[0]
    cost, parent, entered = {tuple(start): 0.0}, {}, {tuple(start): NO_MOVE}
    closed = np.zeros(blocked.shape, bool)
    frontier, expansions = [(0.0, int(start[0] * s + start[1]))], 0
    while frontier:
        g, index = heapq.heappop(frontier)
        cell = np.array([index // s, index % s])
        if closed[tuple(cell)]:
            continue
        if expansions >= budget:
            return None, "timeout"
        closed[tuple(cell)] = True
        expansions += 1
        mask = valid_moves(blocked, cell, closed)
        if tuple(cell) == tuple(goal) or any(tuple(cell + d) == tuple(goal) for d in DIRECTIONS[mask]):
            path, at = [tuple(goal)], tuple(goal)
            parent.setdefault(at, tuple(cell))
            while at != tuple(start):
                at = parent[at]
                path.append(at)
            return np.array(path[::-1]), "ok"
        if not mask.any():
            continue
        z = np.where(mask, logits(cell, entered[tuple(cell)]), -np.inf).astype(np.float64)
        log_p = z - z.max() - np.log(np.exp(z[mask] - z.max()).sum())
        for k in np.flatnonzero(mask):
            nxt = tuple(cell + DIRECTIONS[k])
            if g - log_p[k] < cost.get(nxt, np.inf):
                cost[nxt], parent[nxt], entered[nxt] = g - log_p[k], tuple(cell), int(k)
                heapq.heappush(frontier, (g - log_p[k], int(nxt[0] * s + nxt[1])))
    return None, "no_path"


@pytest.mark.parametrize("config", [TINY_MODEL, HEADING_MODEL], ids=["plain", "heading"])
def test_policy_search_is_complete_and_follows_the_network(config: ModelConfig):
    from navlearn.planning.neural._kernels import NO_PATH, OK, TIMEOUT, policy_search
    from navlearn.planning.neural.encoding import encode, static_channels

    model = _tiny(config, 6)
    rng = np.random.default_rng(7)
    found = {OK: 0, NO_PATH: 0}
    for _ in range(30):
        coarse = np.where(rng.random((32, 32)) < 0.3, 254, 0).astype(np.uint8)
        static = static_channels(coarse)
        free = np.argwhere(coarse == 0)
        start, goal = free[rng.integers(len(free))], free[rng.integers(len(free))]
        blocked = static[0] > 0
        arrays = model.rollout_arrays(static, encode(static, start, goal)[4])
        cells, code, expansions = policy_search(*arrays, blocked, start, goal, blocked.size)
        found[code] += 1
        assert code == (OK if _connected(coarse, start, goal) else NO_PATH)  # complete on the coarse grid
        assert expansions <= blocked.size and (cells[0] == start).all()
        steps = np.diff(cells, axis=0)
        assert (np.abs(steps).max(axis=1) == 1).all() and not blocked[tuple(cells.T)].any()
        diagonal = (steps != 0).all(axis=1)
        assert not (blocked[cells[1:][diagonal, 0], cells[:-1][diagonal, 1]]).any()  # no cut corner
        assert not (blocked[cells[:-1][diagonal, 0], cells[1:][diagonal, 1]]).any()
        if code == OK:
            assert (cells[-1] == goal).all()
            expected, how = _search_in_python(
                _numpy_head(model, static, encode(static, start, goal)[4]), blocked, start, goal, blocked.size
            )
            assert how == "ok" and np.array_equal(cells, expected)
    assert found[OK] >= 10 and found[NO_PATH] >= 3
    open_room = np.zeros((32, 32), np.uint8)
    static = static_channels(open_room)
    far = (np.array([0, 0]), np.array([31, 31]))
    arrays = model.rollout_arrays(static, encode(static, *far)[4])
    assert policy_search(*arrays, static[0] > 0, *far, 3)[1] == TIMEOUT


def test_the_search_answers_where_the_rollout_fails_and_not_for_the_paper():
    from navlearn.planning.neural.model import PaperNet

    torch.manual_seed(6)
    model = build_model(TINY_MODEL).eval()  # untrained: its rollouts wander
    rng = np.random.default_rng(8)
    occ = rng.random((64, 64)) < 0.25
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    cm = Costmap.from_grid(GridMap.from_occupancy(occ, 0.05), robot_radius=0.0, inflation_radius=0.0)
    free = np.argwhere(cm.data == 0)
    greedy = NeuralPlanner(model, EncodingConfig(size=32), backtrack=0, tries=1, search=False)
    searching = NeuralPlanner(model, EncodingConfig(size=32), backtrack=0, tries=1, search=True)
    assert NeuralPlanner(model, EncodingConfig(size=32)).search  # on by default
    assert not NeuralPlanner(model, EncodingConfig(size=32), backtrack=0, tries=1).search  # the paper's rollout
    rescued = 0
    for _ in range(20):
        start, goal = free[rng.integers(len(free))], free[rng.integers(len(free))]
        plain, found = greedy.plan_cells(cm, start, goal), searching.plan_cells(cm, start, goal)
        assert found.ok or not plain.ok  # the search only adds
        rescued += found.ok and not plain.ok
        if found.ok:
            assert (cm.data[found.cells[:, 0], found.cells[:, 1]] < 253).all()
    assert rescued >= 3
    paper = build_model(replace(TINY_MODEL, variant="paper"))
    assert isinstance(paper, PaperNet) and not NeuralPlanner(paper, EncodingConfig(size=32)).search
    with pytest.raises(ConfigError, match="policy search needs the fast variant"):
        NeuralPlanner(paper, EncodingConfig(size=32), search=True)


def _u_turn_map() -> Costmap:
    """A 10 x 10 m room split by a wall with its only gap at the far right: the route between
    the two sides near the left leaves the start-goal box."""
    occ = np.zeros((200, 200), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[98:102, :140] = True
    return Costmap.from_grid(GridMap.from_occupancy(occ, 0.05), robot_radius=0.105)


def test_escalation_widens_the_window_for_routes_that_leave_it():
    cm = _u_turn_map()
    start, goal = np.array([80, 20]), np.array([120, 20])
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), backtrack=4, tries=2, max_size=128)
    windows = [prepared for prepared, _ in planner._windows(cm, start, goal, lambda: True)]
    assert all(_connected(coarse, s, g) for _, coarse, s, g in windows)  # no start-goal box up to 128 is
    assert len({w for w, *_ in windows}) == len(windows)  # each window once
    assert windows[0][0].k * windows[0][0].size > 2 * 81  # widened beyond the box (81 cells with margins)
    whole = [w.k for w, *_ in windows if w == map_window(cm.shape, w.size)]
    assert windows[-1][0] == map_window(cm.shape, windows[-1][0].size)  # then the whole map,
    assert len(whole) > 1 and whole == sorted(whole, reverse=True)  # coarse to fine
    paper = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), backtrack=0, tries=1)
    ((only, _),) = paper._windows(cm, start, goal, lambda: True)
    assert not paper.escalate and only[0].k == 1 and not _connected(*only[1:])  # the first exact one, as before


def _far_gap_map(gap_cells: int = 100) -> Costmap:
    """A 10 x 60 m hall split along its length by a wall whose only gap (`gap_cells` wide, none if
    0) is at the far end: the route between two points near the near end leaves every widened
    start-goal window."""
    occ = np.zeros((200, 1200), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[98:102, :1100] = True
    occ[98:102, 1100 + gap_cells :] = True
    return Costmap.from_grid(GridMap.from_occupancy(occ, 0.05), robot_radius=0.105)


def test_a_route_beyond_every_widened_window_is_found_on_the_whole_map():
    cm = _far_gap_map()
    start, goal = np.array([80, 20]), np.array([120, 20])
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), backtrack=4, tries=2)
    windows = [prepared[0] for prepared, _ in planner._windows(cm, start, goal, lambda: True)]
    assert windows and all(w == map_window(cm.shape, w.size) for w in windows)  # only the whole map connects
    result = planner.plan_cells(cm, start, goal)  # the untrained network: the policy search finds it
    assert result.ok and result.cells[:, 1].max() >= 1100 and (cm.data[tuple(result.cells.T)] < 253).all()


def test_why_no_window_was_rolled_out_on_is_said():
    model = build_model(TINY_MODEL)
    closed = NeuralPlanner(model, EncodingConfig(size=32), backtrack=4, tries=2, max_size=32)
    cm = _far_gap_map(gap_cells=40)  # 2 m: at k = 38 (the whole map at side 32) the gap closes
    result = closed.plan_cells(cm, (20, 600), (180, 600))
    assert result.status is PlanStatus.NO_PATH and not len(result.cells)
    assert result.message == "block-max resampling closes every route in the windows of side <= 32 coarse cells"
    planner = NeuralPlanner(model, EncodingConfig(size=32), backtrack=4, tries=2)
    assert planner.sizes[-1] == 512 and planner.plan_cells(cm, (20, 600), (180, 600)).ok  # 16 S keeps it
    result = planner.plan_cells(_far_gap_map(gap_cells=0), (20, 600), (180, 600))
    assert result.message == "start and goal are not connected on the costmap (4-connected traversable cells)"
    with pytest.raises(ConfigError, match="max_size must be an integer 1..1024"):
        NeuralPlanner(model, EncodingConfig(size=32), max_size=2048)


def test_a_failed_query_labels_the_fine_grid_once(monkeypatch):
    import navlearn.planning.neural.planner as planner_module

    cm, fine = _far_gap_map(gap_cells=0), []
    connected = planner_module._connected
    monkeypatch.setattr(
        planner_module, "_connected", lambda grid, *ends: fine.append(grid is cm.data) or connected(grid, *ends)
    )
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), backtrack=4, tries=2, bidirectional=True)
    assert not planner.plan_cells(cm, (20, 600), (180, 600)).ok
    assert sum(fine) == 1  # for both directions and the message (three labellings before)


def test_start_and_goal_blocks_are_opened_to_their_free_cells_only():
    costs = np.zeros((16, 16), np.uint8)
    costs[2, 2], costs[1, 2] = 254, 100  # inside the start's 2 x 2 block
    costs[13, 13] = 254  # inside the goal's block
    costs[6, 6] = 254  # a blocked block that is neither
    window = make_window(costs.shape, (1, 1), (14, 14), 1.0, EncodingConfig(size=8))
    coarse = coarse_costs(Costmap(costs, 1.0), window)
    ends = window.to_coarse([(1, 1), (14, 14)])
    assert window.k == 2 and (coarse[tuple(ends.T)] == 254).all() and coarse[3, 3] == 254
    opened = open_ends(costs, window, coarse, ends)
    assert opened[tuple(ends[0])] == 100 and opened[tuple(ends[1])] == 0 and opened[3, 3] == 254
    assert (coarse[tuple(ends.T)] == 254).all()  # the input is not changed


def test_shipped_model_solves_the_u_turn_only_with_escalation():
    cm = _u_turn_map()
    start, goal = np.array([80, 20]), np.array([120, 20])
    planner = NeuralPlanner.from_checkpoint(backend="torch")
    result = planner.plan_cells(cm, start, goal)
    assert result.ok and (cm.data[result.cells[:, 0], result.cells[:, 1]] < 253).all()
    assert result.cells[:, 1].max() >= 140  # through the gap
    planner.escalate = False
    assert not planner.plan_cells(cm, start, goal).ok


def _closed_gap_map() -> Costmap:
    """A 20 x 15 m room with a wall down the middle that ends 5 m above the floor; its gap (0.4 m,
    0.2 m free after inflation) lies 2 m above the straight line between the test's start and goal,
    so string pulling cannot find it from the detour below the wall's end."""
    occ = np.zeros((300, 400), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:200, 198:202] = True
    occ[56:64, 198:202] = False
    return Costmap.from_grid(GridMap.from_occupancy(occ, 0.05), robot_radius=0.105)


def test_refinement_takes_the_gap_that_coarse_resampling_closed():
    cm = _closed_gap_map()
    start, goal = np.array([100, 120]), np.array([100, 280])
    planner = NeuralPlanner.from_checkpoint(backend="torch", refine=True)
    window = make_window(cm.shape, start, goal, cm.resolution, planner.encoding)
    first = planner._prepared_window(cm, start, goal, window)
    assert first[0].k == 4 and (first[1][:, (200 - first[0].c0) // 4][:50] >= 253).all()  # the gap is closed at S
    refined = planner.plan_cells(cm, start, goal)
    planner.refine = False
    detour = planner.plan_cells(cm, start, goal)
    assert detour.ok and detour.cells[:, 0].max() > 200  # below the wall's end
    assert refined.ok and refined.cells[:, 0].max() < 150 and refined.cost < 0.7 * detour.cost  # through the gap
    assert (cm.data[refined.cells[:, 0], refined.cells[:, 1]] < 253).all()


def test_refinement_runs_only_for_long_paths_from_coarse_windows():
    model = build_model(TINY_MODEL).eval()
    assert not NeuralPlanner(model, EncodingConfig(size=32)).refine  # off by default (it harms the closed loop)
    planner = NeuralPlanner.from_checkpoint(backend="torch", refine=True)
    sides: list[int] = []
    attempt = planner._attempt
    planner._attempt = lambda costs, prepared, *ends: sides.append(prepared[0].size) or attempt(costs, prepared, *ends)  # type: ignore[method-assign]
    cm = _closed_gap_map()
    assert planner.plan_cells(cm, (100, 120), (100, 180)).ok  # straight, at k = 2
    assert planner.plan_cells(cm, (100, 120), (100, 280)).ok  # a detour at k = 4 (the test above)
    assert sides == [64, 64, 128]


def test_refinement_plans_again_on_the_same_kind_of_window():
    cm = _far_gap_map()  # only the whole map connects start and goal
    start, goal = np.array([80, 20]), np.array([120, 20])
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), backtrack=4, tries=2)
    windows: list[Window] = []
    attempt = planner._attempt
    planner._attempt = lambda costs, prepared, *ends: windows.append(prepared[0]) or attempt(costs, prepared, *ends)  # type: ignore[method-assign]
    plain = planner.plan_cells(cm, start, goal)
    found, tried = windows[-1], len(windows)
    assert found.k > 1 and found == map_window(cm.shape, found.size)  # a long path from the whole map, coarse
    planner.refine = True
    refined = planner.plan_cells(cm, start, goal)
    larger = planner.sizes[planner.sizes.index(found.size) + 1]
    assert windows[tried:] == [*windows[:tried], map_window(cm.shape, larger)]  # then the whole map, finer
    assert refined.ok and plain.ok and windows[-1].k < found.k


def test_refinement_skips_larger_sides_with_cells_no_finer():
    occ = np.zeros((200, 1100), bool)  # an open hall, 1100 cells long: k = 3 at sides 384 and 512
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    cm = Costmap.from_grid(GridMap.from_occupancy(occ, 0.05), robot_radius=0.105)
    start, goal = np.array([80, 20]), np.array([120, 20])
    planner = NeuralPlanner(build_model(TINY_MODEL), EncodingConfig(size=32), refine=True)
    attempts: list[Window] = []
    failed = RolloutResult(np.zeros((0, 2), np.int64), PlanStatus.NO_PATH), None
    planner._attempt = lambda costs, prepared, *ends: attempts.append(prepared[0]) or failed  # type: ignore[method-assign]
    detour = np.array([[80, c] for c in range(20, 1000)] + [[120, c] for c in range(1000, 19, -1)])
    found = (RolloutResult(detour[::10], PlanStatus.OK), detour)
    whole = partial(map_window, cm.shape)
    assert whole(384).k == whole(512).k == 3 and planner.sizes[-2:] == (384, 512)
    assert planner._refined(cm, whole(384), whole, found, start, goal) is found and not attempts
    assert planner._refined(cm, whole(256), whole, found, start, goal) is found  # its re-plan failed
    assert attempts == [whole(384)]  # k = 5 -> 3


def test_init_starts_from_a_checkpoints_weights(data: Path, tmp_path: Path):
    from navlearn.planning.neural.model import load_model

    fast = ModelConfig(variant="fast", size=32, width=8, bottleneck=0)
    cfg = TrainConfig(model=fast, epochs=1, episodes_per_batch=4, rollout_episodes=2, dense_cells=8, seed=1)
    train(cfg, data, tmp_path / "a", progress=False)
    start, _ = load_model(tmp_path / "a" / "last.pt")
    tuned = TrainConfig(model=fast, epochs=1, episodes_per_batch=4, rollout_episodes=2, dense_cells=8, lr=1e-12)
    train(replace(tuned, init=str(tmp_path / "a" / "last.pt")), data, tmp_path / "b", progress=False)
    scratch = tmp_path / "c"
    train(tuned, data, scratch, progress=False)
    after, _ = load_model(tmp_path / "b" / "last.pt")
    other, _ = load_model(scratch / "last.pt")
    w0, w1, w2 = (m.action_head[0].weight for m in (start, after, other))  # type: ignore[index]
    assert torch.allclose(w0, w1, atol=1e-6) and not torch.allclose(w0, w2, atol=1e-3)
    with pytest.raises(ConfigError, match="--init"):
        train(
            replace(tuned, model=replace(fast, width=4), init=str(tmp_path / "a" / "last.pt")),
            data,
            tmp_path / "d",
            progress=False,
        )
    heading = replace(tuned, model=replace(fast, heading=True), init=str(tmp_path / "a" / "last.pt"))
    train(heading, data, tmp_path / "e", progress=False)  # a model without heading starts one with it
    with_heading, config = load_model(tmp_path / "e" / "last.pt")
    assert config.heading and torch.allclose(with_heading.action_head[0].weight, w0, atol=1e-6)  # type: ignore[index]
    with pytest.raises(ConfigError, match="--init"):  # but not the other way round
        train(replace(tuned, init=str(tmp_path / "e" / "last.pt")), data, tmp_path / "f", progress=False)


def test_the_states_a_rollout_visits_join_the_dense_cells(data: Path, tmp_path: Path):
    from navlearn.train.global_planner import ExpertEpisodes, visit_rollouts

    split = load_split(data, "train")
    model = _tiny(HEADING_MODEL, 8)
    episodes = ExpertEpisodes(split, False, 0, dense_cells=4, headings=True, rollout_states=6)
    before = episodes[0]
    visit_rollouts(model, episodes, "cpu")
    cells, entered = episodes.visited[0]
    assert (cells[0] == split.episode_path(0)[0]).all() and entered[0] == NO_MOVE
    steps = zip(cells[:-1], cells[1:], entered[1:], strict=True)
    assert all(DIRECTIONS[m].tolist() == (b - a).tolist() for a, b, m in steps)  # each cell's move into it
    after = episodes[0]
    dense, moves, dense_entered = after[6], after[7], after[8]
    extra = len(dense) - len(before[6])
    assert 0 < extra <= 6 and (moves > 0).all()
    by_cell = {tuple(c): m for c, m in zip(cells.tolist(), entered.tolist(), strict=True)}
    added = zip(dense[-extra:].tolist(), dense_entered[-extra:].tolist(), strict=True)
    assert all(by_cell[tuple(c)] == m for c, m in added)
    cfg = TrainConfig(model=HEADING_MODEL, epochs=1, episodes_per_batch=4, rollout_episodes=2, dense_cells=8,
                      rollout_states=8, max_steps_per_epoch=3)  # fmt: skip
    assert train(cfg, data, tmp_path / "run", progress=False)["epoch"] == 0
    with pytest.raises(ConfigError, match="rollout_states"):
        TrainConfig(model=replace(TINY_MODEL, variant="paper"), rollout_states=8)
