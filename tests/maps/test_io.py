from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from navlearn.errors import MapFormatError
from navlearn.maps import (
    GridMap,
    builtin_map_path,
    load_map,
    read_barn_grid,
    read_barn_path,
    read_movingai_scenarios,
    resolve_map,
    write_map_server,
    write_movingai_map,
)
from tests.map_yaml import THRESHOLDS, map_yaml

ROS_MAPS = [
    "turtlebot3_world_nav2/map.yaml",
    "aws_small_house/map.yaml",
    "turtlebot_apps_willow_2010/willow-2010-02-18-0.10.yaml",
    "radish_intel_lab/intel_lab.yaml",
    "roomba_stage_lse_arena/lse_arena.yaml",
    "nav2_bringup/depot.yaml",
    "nav2_bringup/warehouse.yaml",
]


@pytest.mark.parametrize("rel", ROS_MAPS)
def test_every_ros_map_loads_with_size_orientation_and_origin(external_data, rel):
    path = external_data / "ros_maps" / rel
    meta = yaml.safe_load(path.read_text())
    gm = load_map(path)
    pixels = np.asarray(Image.open(path.parent / meta["image"]).convert("L"), dtype=float)
    assert gm.shape == pixels.shape  # (rows = image height, cols = image width)
    p = 1.0 - pixels / 255.0
    expected = np.where(p > meta["occupied_thresh"], 100, np.where(p < meta["free_thresh"], 0, -1))
    assert np.array_equal(gm.data, np.flipud(expected)), "row 0 must be the image's bottom row"
    assert gm.resolution == meta["resolution"]
    assert gm.origin == tuple(float(v) for v in meta["origin"])
    assert gm.free.any() and gm.occupied.any()


def test_movingai_maps_load_top_line_last(external_data):
    for path in sorted((external_data / "movingai").glob("*.map")):
        lines = path.read_text().splitlines()
        h, w = int(lines[1].split()[1]), int(lines[2].split()[1])
        gm = load_map(path)
        assert gm.shape == (h, w)
        top = np.array([ch in ".GS" for ch in lines[4]])
        assert np.array_equal(gm.free[-1], top)


def test_movingai_scenario_cells_index_load_map_data(external_data):
    gm = load_map(external_data / "movingai" / "arena.map")
    problems = read_movingai_scenarios(external_data / "movingai" / "arena.map.scen")
    assert problems[0].start_cell == (49 - 1 - 11, 1) and problems[0].optimal_length == 1.0
    for p in problems:
        assert gm.free[p.start_cell] and gm.free[p.goal_cell]


def test_barn_grids_and_paths_in_barn_geometry(external_data):
    grids = sorted((external_data / "barn" / "grid_files").glob("*.npy"))
    assert len(grids) == 50
    for grid_file in grids:
        raw = np.load(grid_file)
        gm = read_barn_grid(grid_file)
        assert gm.shape == (30, 30) and gm.resolution == 0.15
        assert gm.occupied[:, 0].all() and gm.occupied[:, 29].all()  # BARN rows 0 and 29: side walls (along x)
        r, c = 5, 17
        centre = gm.cell_to_world([(c, r)])[0]
        assert np.allclose(centre, [-4.425 + 0.15 * r, 5.175 + 0.15 * c])
        assert gm.occupied[c, r] == bool(raw[r, c])
        path = read_barn_path(str(grid_file).replace("grid_files/grid_", "path_files/path_"))
        assert gm.free[path[:, 0], path[:, 1]].all()


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 30), st.integers(1, 30), st.integers(0, 2**31 - 1), st.sampled_from(["trinary", "raw"]))
def test_map_server_round_trip(tmp_path_factory, rows, cols, seed, mode):
    rng = np.random.default_rng(seed)
    gm = GridMap(rng.choice([0, 100, -1], size=(rows, cols)).astype(np.int8), 0.05, (1.5, -2.0, 0.0))
    out = write_map_server(gm, tmp_path_factory.mktemp("m") / "m.yaml", mode=mode)
    back = load_map(out)
    assert np.array_equal(back.data, gm.data)
    assert back.origin == gm.origin and back.resolution == gm.resolution


def test_scale_mode_and_negate_and_png(tmp_path: Path):
    pixels = np.array([[0, 128, 255]], np.uint8)  # image top row
    Image.fromarray(pixels, mode="L").save(tmp_path / "m.png")
    base = {"image": "m.png", "resolution": 0.1, "origin": [0, 0, 0], "occupied_thresh": 0.65, "free_thresh": 0.196}
    base["negate"] = 0
    (tmp_path / "scale.yaml").write_text(yaml.safe_dump({**base, "mode": "scale"}))
    assert load_map(tmp_path / "scale.yaml").data.tolist() == [
        [100, 67, 0]
    ]  # rint(100 * (0.498 - 0.196) / (0.65 - 0.196))
    (tmp_path / "neg.yaml").write_text(yaml.safe_dump({**base, "negate": 1}))
    assert load_map(tmp_path / "neg.yaml").data.tolist() == [[0, -1, 100]]
    rgba = np.zeros((1, 2, 4), np.uint8)
    rgba[..., 3] = [255, 0]
    rgba[..., :3] = 128
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "a.png")
    (tmp_path / "alpha.yaml").write_text(yaml.safe_dump({**base, "image": "a.png", "mode": "scale"}))
    assert load_map(tmp_path / "alpha.yaml").data.tolist() == [[67, -1]]


def test_trinary_alpha_raw_and_16_bit_pixels_read_as_nav2_reads_them(tmp_path: Path):
    base = {"resolution": 0.1, "origin": [0, 0, 0], "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    grey_alpha = np.zeros((1, 5, 2), np.uint8)
    grey_alpha[0, :, 0] = [0, 100, 205, 254, 205]
    grey_alpha[0, :, 1] = [255, 255, 255, 255, 0]  # opaque, and one transparent 205
    Image.fromarray(grey_alpha, mode="LA").save(tmp_path / "la.png")
    (tmp_path / "la.yaml").write_text(yaml.safe_dump({**base, "image": "la.png"}))
    # shade = (3 grey + alpha) / 4 / 255: opaque grey 205 -> 217.5, p = 0.147 < 0.196: free, as in Nav2;
    # transparent 205 -> 153.75, p = 0.397: unknown
    assert load_map(tmp_path / "la.yaml").data.tolist() == [[100, -1, 0, 0, -1]]
    Image.fromarray(np.array([[0, 100, 101, 254, 255]], np.uint8), mode="L").save(tmp_path / "raw.png")
    (tmp_path / "raw.yaml").write_text(yaml.safe_dump({**base, "image": "raw.png", "mode": "raw"}))
    assert load_map(tmp_path / "raw.yaml").data.tolist() == [[0, 100, -1, -1, -1]]  # above 100: unknown
    Image.fromarray(np.array([[0, 32768, 65535]], np.uint16)).save(tmp_path / "deep.png")
    (tmp_path / "deep.yaml").write_text(yaml.safe_dump({**base, "image": "deep.png"}))
    assert load_map(tmp_path / "deep.yaml").data.tolist() == [[100, -1, 0]]
    for maxval in (1023, 65535):  # map_server's usual format, 16 bits deep (PIL reads it as mode "I")
        pixels = np.array([[0, maxval // 2, maxval]], ">u2").tobytes()
        (tmp_path / "deep.pgm").write_bytes(f"P5\n3 1\n{maxval}\n".encode() + pixels)
        (tmp_path / "pgm.yaml").write_text(yaml.safe_dump({**base, "image": "deep.pgm"}))
        assert load_map(tmp_path / "pgm.yaml").data.tolist() == [[100, -1, 0]]


def test_scale_round_trip(tmp_path: Path):
    gm = GridMap(np.array([[0, 100, -1], [100, 0, 0]], np.int8), 0.05)
    assert np.array_equal(load_map(write_map_server(gm, tmp_path / "s.yaml", mode="scale")).data, gm.data)


def test_movingai_round_trip(tmp_path: Path):
    gm = GridMap(np.array([[0, 100, 0], [0, 0, 100]], np.int8), 1.0)
    back = load_map(write_movingai_map(gm, tmp_path / "x.map"))
    assert np.array_equal(back.data, gm.data)


HEAD = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("image: m.pgm\nresolution: 0.05\n", "origin"),
        ("image: m.pgm\nresolution: abc\norigin: [0, 0, 0]\n", "resolution"),
        ("image: m.pgm\nresolution: 1.0e-300\norigin: [0, 0, 0]\n", r"'resolution' must be in \[0.0001, 100.0\]"),
        ("image: m.pgm\nresolution: 1.0e300\norigin: [0, 0, 0]\n", r"'resolution' must be in \[0.0001, 100.0\]"),
        ("image: m.pgm\nresolution: 0.05\norigin: [1.0e200, 0, 0]\n", r"'origin' must have \|x\|, \|y\| <= 1e\+08"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", "origin"),
        (HEAD + THRESHOLDS + "mode: fancy\n", "mode"),
        (map_yaml("missing.pgm"), "image file not found"),
        (map_yaml("bad.pgm"), r"cannot read image .*bad.pgm \(not an image format"),
        ("image:\nresolution: 0.05\norigin: [0, 0, 0]\n", "field 'image' must name the image file, got None"),
        ("image: 3\nresolution: 0.05\norigin: [0, 0, 0]\n", "field 'image' must name the image file, got 3"),
        ("- just\n- a list\n", "mapping"),
        ("image: [unclosed\n", "YAML"),
        (HEAD + "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.9\n", "need 0 <= free_thresh < occupied_thresh"),
        (HEAD + "occupied_thresh: 0.65\nfree_thresh: 0.196\n", "missing required field 'negate'"),
        (HEAD + "negate: 0\noccupied_thres: 0.9\nfree_thresh: 0.196\n", "missing required field 'occupied_thresh'"),
        (HEAD + "negate: 0\noccupied_thresh: 0.65\n", "missing required field 'free_thresh'"),
    ],
)
def test_malformed_map_server_files_are_named(tmp_path: Path, content, message):
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(tmp_path / "m.pgm")
    (tmp_path / "bad.pgm").write_bytes(b"not an image")
    path = tmp_path / "map.yaml"
    path.write_text(content)
    with pytest.raises(MapFormatError, match=message):
        load_map(path)


def test_other_bad_files(tmp_path: Path):
    with pytest.raises(MapFormatError, match="not found"):
        load_map(tmp_path / "nope.yaml")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(MapFormatError, match="unknown map format"):
        load_map(tmp_path / "x.txt")
    (tmp_path / "short.map").write_text("type octile\nheight 3\nwidth 2\nmap\n..\n..\n")
    with pytest.raises(MapFormatError, match="expected 3 rows"):
        load_map(tmp_path / "short.map")
    (tmp_path / "bad.npy").write_bytes(b"garbage")
    with pytest.raises(MapFormatError, match=r"\.npy"):
        load_map(tmp_path / "bad.npy")
    np.save(tmp_path / "empty.npy", np.zeros((0, 5), np.int8))
    with pytest.raises(MapFormatError, match=r"empty\.npy: a 0 x 5 map has no cells"):
        load_map(tmp_path / "empty.npy")
    np.save(tmp_path / "no_path.npy", np.zeros((0, 2), np.int64))
    with pytest.raises(MapFormatError, match=r"no_path\.npy: a BARN path is an \(N, 2\) array with N >= 1"):
        read_barn_path(tmp_path / "no_path.npy")
    np.save(tmp_path / "three.npy", np.full((3, 3), 3))
    with pytest.raises(MapFormatError, match="0 and 1"):
        load_map(tmp_path / "three.npy")
    (tmp_path / "s.scen").write_text("version 1\n0\tm.map\t4\t4\t1\t1\t9\t9\t3.0\n")
    with pytest.raises(MapFormatError, match="outside"):
        read_movingai_scenarios(tmp_path / "s.scen")
    (tmp_path / "s.scen").write_text("version 1\n0\tm.map\t4\t5\t1\t1\t2\t2\t1.4\n")
    grid = GridMap(np.zeros((4, 4), np.int8), 1.0, name="m")
    with pytest.raises(MapFormatError, match=r"line 2: a problem of a 4x5 map \(m.map\), not of m's 4x4"):
        read_movingai_scenarios(tmp_path / "s.scen", grid)  # its rows counted from the top would move
    assert len(read_movingai_scenarios(tmp_path / "s.scen")) == 1


def test_builtin_map_ships_inside_the_package():
    path = builtin_map_path("turtlebot3_world")
    assert "navlearn" in str(path) and "shared" not in str(path)
    assert resolve_map("turtlebot3_world").shape == (384, 384)
    with pytest.raises(MapFormatError, match="built-in maps"):
        builtin_map_path("moon")


@pytest.mark.parametrize("suffix", [".png", ".bmp"])
def test_a_palette_image_without_transparency_reads_as_its_grey_shades(tmp_path: Path, suffix: str):
    """An indexed image (GIMP's "Indexed", pngquant, an 8-bit BMP) has no alpha channel for Nav2
    (GraphicsMagick's matte is off without a tRNS chunk): it was read with an alpha of 255 averaged
    into trinary's shade, so unknown 205 read as free (a map-format audit's finding)."""
    img = Image.fromarray(np.array([[0, 1, 2, 1]], np.uint8), "P")
    img.putpalette([0, 0, 0, 205, 205, 205, 254, 254, 254])
    img.save(tmp_path / f"m{suffix}")
    (tmp_path / "m.yaml").write_text(map_yaml(f"m{suffix}"))
    assert load_map(tmp_path / "m.yaml").data.tolist() == [[100, -1, 0, -1]]  # as the greyscale image reads


def test_a_trns_colour_makes_grey_and_rgb_pixels_transparent(tmp_path: Path):
    """A PNG's tRNS chunk gives a grey or RGB image its alpha (Nav2: matte on); in scale mode its
    transparent pixels are unknown. They read as their grey before."""
    Image.fromarray(np.array([[0, 205, 254, 128]], np.uint8), "L").save(tmp_path / "l.png", transparency=205)
    (tmp_path / "l.yaml").write_text(map_yaml("l.png", extra="mode: scale\n"))
    assert load_map(tmp_path / "l.yaml").data.tolist() == [[100, -1, 0, 67]]
    rgb = np.repeat(np.array([[0, 205, 254, 128]], np.uint8)[..., None], 3, axis=2)
    Image.fromarray(rgb, "RGB").save(tmp_path / "rgb.png", transparency=(205, 205, 205))
    (tmp_path / "rgb.yaml").write_text(map_yaml("rgb.png", extra="mode: scale\n"))
    assert load_map(tmp_path / "rgb.yaml").data.tolist() == [[100, -1, 0, 67]]
    (tmp_path / "t.yaml").write_text(map_yaml("l.png"))  # trinary: (3 x 205 + 0) / 4 -> p = 0.40: unknown
    assert load_map(tmp_path / "t.yaml").data.tolist() == [[100, -1, 0, -1]]


def test_a_trinary_write_that_would_read_unknown_back_as_free_is_refused(tmp_path: Path):
    """Nav2's default free_thresh 0.25 reads the unknown pixel 205 (p = 0.196) as free: such a
    write lost every unknown cell silently (a map-format audit's finding)."""
    grid = GridMap(np.array([[0, -1, 100, 20]], np.int8), 0.05)
    with pytest.raises(MapFormatError, match="unknown cells \\(205\\) back as free"):
        write_map_server(grid, tmp_path / "a.yaml", free_thresh=0.25)
    assert not list(tmp_path.iterdir())  # nothing written
    known = GridMap(np.array([[0, 100, 20, 21]], np.int8), 0.05)  # no unknown cell: any threshold is faithful
    write_map_server(known, tmp_path / "b.yaml", free_thresh=0.25)
    # as Nav2's map_saver: free up to rint(100 free_thresh) = 25, so 20 and 21 are written free
    assert load_map(tmp_path / "b.yaml").data.tolist() == [[0, 100, 0, 0]]
    write_map_server(grid, tmp_path / "c.yaml")  # 0.196: 20 <= rint(19.6) is free; unknown stays unknown
    assert load_map(tmp_path / "c.yaml").data.tolist() == [[0, -1, 100, 0]]
