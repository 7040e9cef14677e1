"""Episode figures and animations."""

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from navlearn.errors import InputError
from navlearn.sim.episode import run_episode
from navlearn.sim.render import animation_frames, box_corners, save_episode_animation, save_episode_figure
from navlearn.sim.scenarios import load_scenario


def test_animation_frames_are_evenly_spaced_with_both_ends():
    assert animation_frames(5, 10).tolist() == [0, 1, 2, 3, 4]
    frames = animation_frames(400, 120)
    assert len(frames) == 120 and frames[0] == 0 and frames[-1] == 399 and (np.diff(frames) > 0).all()
    with pytest.raises(InputError):
        animation_frames(0, 10)


def test_episode_animation_is_a_small_gif_of_the_run(tmp_path: Path):
    scenario = load_scenario("static")
    record = run_episode(scenario, controller="dwa", seed=0, keep_scans=True)
    gif = save_episode_animation(tmp_path / "run.gif", scenario, record, fps=10, max_frames=12)
    image = Image.open(gif)
    assert image.format == "GIF" and image.n_frames == 12 and image.info["duration"] == 100
    frames = []
    for i in (0, 11):
        image.seek(i)
        frames.append(np.asarray(image.convert("RGB"), dtype=np.int16))
    assert np.abs(frames[0] - frames[1]).sum() > 0  # the robot moved
    assert save_episode_figure(tmp_path / "run.png", scenario, [record]).stat().st_size > 10_000


def test_episode_animation_needs_the_scans(tmp_path: Path):
    scenario = load_scenario("static")
    record = run_episode(scenario, controller="dwa", seed=0)
    with pytest.raises(InputError, match="keep_scans"):
        save_episode_animation(tmp_path / "run.gif", scenario, record)
    assert not (tmp_path / "run.gif").exists()


def test_figures_draw_the_people(tmp_path: Path):
    from dataclasses import replace

    from navlearn.sim.crowds import with_walkers

    scenario = with_walkers(load_scenario("static"), 2, np.random.default_rng(0))
    record = run_episode(scenario, controller="dwa", seed=0, keep_scans=True)
    nobody = replace(record, people=np.zeros((0, 0, 3)))
    with_people = np.asarray(Image.open(save_episode_figure(tmp_path / "p.png", scenario, [record])).convert("L"))
    without = np.asarray(Image.open(save_episode_figure(tmp_path / "b.png", scenario, [nobody])).convert("L"))
    assert with_people.shape == without.shape and (with_people != without).mean() > 0.001
    gif = Image.open(save_episode_animation(tmp_path / "p.gif", scenario, record, max_frames=4))
    assert gif.n_frames == 4


def test_box_corners_turn_with_the_heading():
    corners = box_corners(np.array([[1.0, 2.0, np.pi / 2, 0.5, 0.2]]))  # 1 m x 0.4 m, turned a quarter
    assert corners.shape == (1, 4, 2)
    assert np.allclose(corners[0], [[0.8, 2.5], [0.8, 1.5], [1.2, 1.5], [1.2, 2.5]])


def test_figures_and_animations_draw_carts_and_doors(tmp_path: Path):
    """Carts and doors were never drawn: lidar returns from a cart sat on empty floor in a GIF."""
    from dataclasses import replace

    from navlearn.sim.movers import Cart, Door, MoverSet

    movers = MoverSet(carts=(Cart((4.0, 7.6), (5.4, 7.6), speed=0.3),), doors=(Door(4.5, 6.0, 0.0, 0.9, opens_at=2.0),))
    scenario = replace(load_scenario("static"), movers=movers)
    record = run_episode(scenario, controller="dwa", seed=0, keep_scans=True)
    assert record.boxes.shape[1:] == (2, 5)
    nothing = replace(record, boxes=np.zeros((0, 0, 5)))
    drawn = np.asarray(Image.open(save_episode_figure(tmp_path / "c.png", scenario, [record])).convert("L"))
    bare = np.asarray(Image.open(save_episode_figure(tmp_path / "n.png", scenario, [nothing])).convert("L"))
    assert drawn.shape == bare.shape and (drawn != bare).mean() > 0.001
    gif = Image.open(save_episode_animation(tmp_path / "c.gif", scenario, record, max_frames=4))
    frames = []
    for i in range(gif.n_frames):
        gif.seek(i)
        frames.append(np.asarray(gif.convert("RGB")))
    tan = [int((np.abs(f.astype(int) - (210, 180, 140)).sum(axis=2) < 30).sum()) for f in frames]
    assert min(tan) > 50, tan  # the boxes in every frame


def test_every_planner_of_a_figure_gets_its_own_colour():
    from navlearn.sim.render import CONTROLLER_COLOURS, controller_colours

    names = ["dwa", "dwa_dynamic", "bc_crowd", "ppo_crowd", "learned", "mine"]
    colours = controller_colours(names)
    assert len(set(colours.values())) == len(names)
    assert all(colours[n] == CONTROLLER_COLOURS[n] for n in ("dwa", "dwa_dynamic", "learned"))
