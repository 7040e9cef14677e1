import re
from pathlib import Path

import pytest

from navlearn.config import load_yaml
from navlearn.errors import ConfigError
from navlearn.experiments import reproduce as rep

STAGES = ("global_data", "global_train", "global_eval", "bc", "ppo", "local_eval")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("reproduce")
    rep.reproduce("tiny", out, progress=False)
    return out


def test_a_tiny_reproduce_writes_every_table(tiny_run: Path):
    html, md = tiny_run / "report.html", tiny_run / "report.md"
    assert html.is_file() and md.is_file()
    text = md.read_text()
    for table in ("Table I", "Tables II-IV", "Table V", "Table VI", "Tables VII-VIII"):
        assert table in text
    assert "Paper:" in text and "91.94%" in text
    assert "`tiny` is a smoke test of the pipeline" in text and "not the shipped ones" in text  # a report audit's
    assert "data:image/png;base64," in html.read_text()
    assert all((tiny_run / s / "stage.json").is_file() for s in STAGES)


@pytest.mark.parametrize("stamp", ["missing", "damaged"])
def test_an_interrupted_reproduce_resumes_without_redoing_finished_stages(tiny_run: Path, monkeypatch, stamp: str):
    path = tiny_run / "local_eval" / "stage.json"
    if stamp == "missing":
        path.unlink()  # as if the last stage had been interrupted
    else:
        path.write_text(path.read_text()[:20])  # a truncated copy: the stage runs again
    ran = []
    for name in ("_global_data", "_global_train", "_global_eval", "_bc", "_ppo"):
        monkeypatch.setattr(rep, name, lambda *a, _n=name, **k: ran.append(_n))
    real = rep._local_eval
    monkeypatch.setattr(rep, "_local_eval", lambda *a, **k: (ran.append("_local_eval"), real(*a, **k)))
    rep.reproduce("tiny", tiny_run, progress=False)
    assert ran == ["_local_eval"] and (tiny_run / "local_eval" / "stage.json").is_file()


def test_a_folder_of_another_config_is_refused(tiny_run: Path, tmp_path: Path):
    other = tmp_path / "other.yaml"
    other.write_text("global_data: quick\n")
    with pytest.raises(ConfigError, match="another config"):
        rep.reproduce("tiny", tiny_run, progress=False, config=other)
    assert rep.preset("tiny", other).global_data == "quick"
    assert load_yaml(rep.ReproducePreset, tiny_run / "config.yaml") == rep.preset("tiny")


def test_the_report_renders_in_a_real_browser(tiny_run: Path, tmp_path: Path):
    from tests.browser import assert_renders, open_page

    md = (tiny_run / "report.md").read_text()
    report = open_page(tiny_run / "report.html", tmp_path / "reproduce_report.png")
    assert_renders(report, images=md.count("!["))
    assert report.title == "navlearn reproduce: preset tiny"
    assert "Score (BARN formula)" not in md  # the tiny preset runs no BARN suite


@pytest.mark.parametrize(
    ("yaml", "needle"), [("local_runs: 0\n", "local_runs must be >= 1"), ("suites: [foo]\n", "unknown ['foo']")]
)
def test_a_bad_last_stage_is_refused_before_the_first(tmp_path: Path, yaml: str, needle: str):
    # before, these were found when the last stage began, after data, training, BC and PPO
    config = tmp_path / "bad.yaml"
    config.write_text(yaml)
    with pytest.raises(ConfigError, match=re.escape(needle)):
        rep.reproduce("tiny", tmp_path / "out", config=config)
    assert not (tmp_path / "out" / "global_data").exists()
