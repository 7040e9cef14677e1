"""No code runs from a model file: crafted payloads that would create a file, for every loader.

Each payload is checked to be live (the unsafe loader does create the file), then given to the
loader as a user would: the file is never created and the error is one line, exit 2."""

import base64
import io
import json
import struct
import zipfile
from pathlib import Path

import pytest
import torch

from navlearn.cli.main import main
from navlearn.errors import NavlearnError
from navlearn.planning.neural.model import FORMAT


class Payload:
    """Unpickles as open(marker, "w"): creates the marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (open, (self.marker, "w"))


def crafted(path: Path, marker: Path, fmt: str = FORMAT) -> Path:
    """A torch file of the right format whose state dict is the payload."""
    config = {"variant": "fast", "size": 32, "width": 8, "bottleneck": 4}
    torch.save({"format": fmt, "model_config": config, "config": config, "state_dict": Payload(marker)}, path)
    return path


def test_the_payload_is_live_under_an_unsafe_load(tmp_path: Path):
    marker = tmp_path / "pwned"
    torch.load(crafted(tmp_path / "m.pt", marker), weights_only=False)
    assert marker.exists()


def _plan(m: str) -> list[str]:
    return ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"] + [
        "--backend",
        "torch",
        "--model",
        m,
    ]


CLI_LOADERS = {
    "plan --model": _plan,
    "evaluate global --model": lambda m: (
        ["evaluate", "global", "--maps", "office_open", "--planner", "neural"]
        + ["--pairs", "1", "--backend", "torch", "--model", m]
    ),
    "evaluate global --paper-model": lambda m: (
        ["evaluate", "global", "--maps", "office_open"]
        + ["--planner", "neural_paper", "--pairs", "1", "--paper-model", m]
    ),
    "export onnx --model": lambda m: ["export", "onnx", "--model", m, "--out", m + ".onnx"],
    "export onnx --kind local --model": lambda m: (
        ["export", "onnx", "--kind", "local", "--model", m] + ["--out", m + ".onnx"]
    ),
    "evaluate local --controller learned --model": lambda m: (
        ["evaluate", "local", "--suite", "static"] + ["--runs", "1", "--controller", "learned", "--model", m]
    ),
}


@pytest.mark.parametrize(
    ("loader", "fmt", "message"),
    [
        ("plan --model", FORMAT, "refused the navlearn neural-planner checkpoint"),
        ("evaluate global --model", FORMAT, "refused the navlearn neural-planner checkpoint"),
        ("evaluate global --paper-model", FORMAT, "refused the navlearn neural-planner checkpoint"),
        ("export onnx --model", FORMAT, "refused the navlearn neural-planner checkpoint"),
        ("export onnx --kind local --model", "navlearn-learned-dwa-v1", "refused the learned-DWA model"),
        ("evaluate local --controller learned --model", "navlearn-learned-dwa-v1", "refused the learned-DWA model"),
    ],
)
def test_cli_model_loaders_refuse_a_crafted_file(loader: str, fmt: str, message: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    marker = tmp_path / "pwned"
    model = crafted(tmp_path / "model.pt", marker, fmt)
    code = main(CLI_LOADERS[loader](str(model)))
    err = capsys.readouterr().err
    assert (code, marker.exists()) == (2, False)
    assert err.count("\n") == 1 and err.startswith("navlearn: error: ") and message in err, err
    assert "weights_only" not in err.lower().replace(" ", "_")


def test_a_crafted_last_pt_is_refused_on_resume(expert: Path, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    marker = tmp_path / "pwned"
    run = tmp_path / "run"
    run.mkdir()
    crafted(run / "last.pt", marker)
    args = ["train", "global", "--data", str(expert), "--out", str(run), "--width", "8", "--epochs", "1"]
    assert main(args) == 2 and not marker.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "last.pt: cannot read the checkpoint (refused the checkpoint" in err, err


def test_a_crafted_bc_last_pt_is_refused(tmp_path: Path):
    from navlearn.train import bc
    from navlearn.train.common import load_checkpoint

    marker = tmp_path / "pwned"
    with pytest.raises(NavlearnError, match="cannot read the checkpoint .refused") as info:
        load_checkpoint(crafted(tmp_path / "last.pt", marker, bc.CHECKPOINT_FORMAT), {}, bc.CHECKPOINT_FORMAT)
    assert not marker.exists() and "\n" not in str(info.value)


def test_the_ros_node_global_model_refuses_a_crafted_file(tmp_path: Path):
    from navlearn.ros import core
    from navlearn.ros.config import NodeConfig

    build = getattr(core, "node_navigator", None) or core.Navigator  # the node's entry (renamed in the redesign)
    marker = tmp_path / "pwned"
    model = crafted(tmp_path / "model.pt", marker)
    with pytest.raises(NavlearnError, match="refused the navlearn neural-planner checkpoint") as info:
        build(NodeConfig(global_planner="neural", global_model=str(model)))
    assert not marker.exists() and "\n" not in str(info.value)


def _ppo_agent():  # type: ignore[no-untyped-def]
    from stable_baselines3 import PPO

    from navlearn.sim.env import DWASelectEnv
    from navlearn.train import ppo

    kwargs = {"selector": {"hidden": [8]}, "critic_hidden": (8,)}
    env = DWASelectEnv(scenario_seeds=ppo.PPO_SEEDS)
    return PPO(ppo.SoftMaskPolicy, env, n_steps=32, batch_size=32, policy_kwargs=kwargs, device="cpu")


def _rewrite_zip(path: Path, member: str, data: bytes) -> None:
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    members[member] = data
    with zipfile.ZipFile(path, "w") as z:
        for name, content in members.items():
            z.writestr(name, content)


def test_ppo_resume_never_unpickles_last_zip(tmp_path: Path):
    import cloudpickle
    from stable_baselines3 import PPO

    from navlearn.train.ppo import _resume

    agent = _ppo_agent()
    last, meta = tmp_path / "last.zip", tmp_path / "run.json"
    agent.save(last)
    meta.write_text(json.dumps({"config": {"c": 1}, "bc_model": "b", "best": {"timesteps": 64}}))
    marker = tmp_path / "pwned"
    with zipfile.ZipFile(last) as z:
        data = json.loads(z.read("data"))
    data["policy_class"][":serialized:"] = base64.b64encode(cloudpickle.dumps(Payload(marker))).decode()
    data["num_timesteps"], data["_n_updates"] = 64, 2  # the counters, read from the zip as JSON
    _rewrite_zip(last, "data", json.dumps(data).encode())
    with pytest.raises(Exception):  # noqa: B017 - SB3's own loader runs the payload (then fails on its result)
        PPO.load(last, device="cpu")
    assert marker.exists()
    marker.unlink()
    fresh = _ppo_agent()
    assert _resume(fresh, last, meta, {"c": 1}, "b") == {"timesteps": 64}  # the tensors load; no object is unpickled
    assert not marker.exists() and fresh.num_timesteps == 64 and fresh._n_updates == 2
    assert all(torch.equal(a, b) for a, b in zip(fresh.policy.parameters(), agent.policy.parameters(), strict=True))
    buffer = io.BytesIO()
    torch.save({"x": Payload(marker)}, buffer)
    _rewrite_zip(last, "policy.pth", buffer.getvalue())
    with pytest.raises(NavlearnError, match="last.zip: cannot read the checkpoint") as info:
        _resume(_ppo_agent(), last, meta, {"c": 1}, "b")
    assert not marker.exists() and "\n" not in str(info.value)
    with pytest.raises(NavlearnError, match="another config"):
        _resume(_ppo_agent(), last, meta, {"c": 2}, "b")
    with pytest.raises(NavlearnError, match="another BC model"):
        _resume(_ppo_agent(), last, meta, {"c": 1}, "c")
    meta.write_text(json.dumps({"config": {"c": 1}, "best": {"timesteps": 64}}))  # written before bc_model was
    with pytest.raises(NavlearnError, match="from an older navlearn, whose runs resume differently"):
        _resume(_ppo_agent(), last, meta, {"c": 1}, "b")
    meta.write_text(json.dumps({"config": {"c": 1}, "bc_model": "b", "best": {"timesteps": 64}}))
    meta.write_text("{")
    with pytest.raises(NavlearnError, match="run.json: missing or unreadable"):
        _resume(_ppo_agent(), last, meta, {"c": 1}, "b")


def test_exporting_an_onnx_file_asks_for_its_pt(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """It said 'cannot read the navlearn neural-planner checkpoint (not a torch file, or truncated)'."""
    from navlearn.cli.main import main
    from navlearn.planning.neural.planner import shipped_model_path

    onnx = str(shipped_model_path().with_suffix(".onnx"))
    assert main(["export", "onnx", "--model", onnx, "--out", str(tmp_path / "x.onnx")]) == 2
    assert "an ONNX export plans" in capsys.readouterr().err and not (tmp_path / "x.onnx").exists()


def test_a_checkpoint_with_a_flipped_byte_in_a_weight_is_refused(tmp_path: Path) -> None:
    """torch's zip reader skips the members' CRC-32: a damaged best.pt planned and exported as if
    whole (a training review's finding)."""
    from navlearn.checkpoint import load_torch
    from navlearn.planning.neural.planner import shipped_model_path

    data = bytearray(shipped_model_path().read_bytes())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as archive:
        member = max(archive.infolist(), key=lambda m: m.file_size)  # the largest weight tensor
    name_length, extra_length = struct.unpack_from("<HH", data, member.header_offset + 26)  # the local header's
    offset = member.header_offset + 30 + name_length + extra_length + member.file_size // 2
    data[offset] ^= 0x40  # one bit of one float: the archive still opens and torch still loads it
    damaged = tmp_path / "best.pt"
    damaged.write_bytes(bytes(data))
    assert torch.load(damaged, weights_only=True)  # the damage is silent to torch
    with pytest.raises(NavlearnError, match=f"best.pt: the model is damaged: its member {member.filename} fails"):
        load_torch(damaged, "model")
