"""``posecast import ltd|hisrep``: the authors' ckpt_best.pth.tar layout, checked key by key, and the run it makes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.api import import_model
from posecast.cli import main
from posecast.config import load_config
from posecast.errors import InputError
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_entry

KINDS = {"ltd": ("h36m3d/ltd", "gcn.", "h36m-3d-8", 10), "hisrep": ("h36m3d/hisrep", "", "h36m-3d-256", 50)}


def _authors_model(kind: str, seed: int = 0):
    """A randomly initialised module of the preset's size, BatchNorm statistics moved off their start."""
    cfg = load_config(KINDS[kind][0])
    torch.manual_seed(seed)
    model = build_model(cfg.model, skeleton="h36m", rep="xyz")
    with torch.no_grad():
        for name, buf in model.named_buffers():
            if name.endswith("running_mean"):
                buf.normal_(0, 5)
            elif name.endswith("running_var"):
                buf.uniform_(0.5, 4)
    return model.eval()


def _authors_checkpoint(kind: str, path: Path, *, data_parallel: bool = True, model=None) -> Path:
    """``log.save_ckpt``'s layout: epoch, lr, err (a numpy scalar, as the authors'), state_dict, optimizer."""
    model = model or _authors_model(kind)
    prefix = KINDS[kind][1]
    state = {("module." if data_parallel else "") + k.removeprefix(prefix): v for k, v in model.state_dict().items()}
    optimizer = torch.optim.Adam(model.parameters(), lr=5e-4)
    torch.save(
        {"epoch": 37, "lr": 1.2e-4, "err": np.float64(57.25), "state_dict": state, "optimizer": optimizer.state_dict()},
        path,
    )
    return path


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("data_parallel", [True, False])
def test_import_gives_the_source_modules_predictions(kind, data_parallel, tmp_path):
    model = _authors_model(kind, seed=3)
    src = _authors_checkpoint(kind, tmp_path / "ckpt_best.pth.tar", data_parallel=data_parallel, model=model)
    best = import_model(kind, src, out=tmp_path / "run")
    forecaster = Forecaster.load(best)
    assert type(forecaster.model) is model_entry(kind).cls and forecaster.model_config.backbone == kind
    assert forecaster.meta["preset"] == f"{kind}-released"
    assert forecaster.meta["imported_from"]["epoch"] == 37 and forecaster.meta["imported_from"]["err"] == 57.25
    seed = torch.cumsum(torch.randn(3, KINDS[kind][3], 66) * 0.01, dim=1)
    with torch.no_grad():
        torch.testing.assert_close(forecaster.model.predict(seed, 25), model.predict(seed, 25))


def test_a_checkpoint_without_batchnorm_counters_imports(tmp_path):
    """PyTorch < 0.4.1 (LTD's time) saved no ``num_batches_tracked``."""
    model = _authors_model("ltd")
    state = {k.removeprefix("gcn."): v for k, v in model.state_dict().items() if "num_batches_tracked" not in k}
    torch.save({"epoch": 1, "err": 3.0, "state_dict": state}, tmp_path / "old.pth.tar")
    import_model("ltd", tmp_path / "old.pth.tar", out=tmp_path / "run")


def _bad(kind: str, case: str, tmp_path: Path) -> Path:
    path = tmp_path / f"{case}.pth.tar"
    good = _authors_checkpoint(kind, tmp_path / "good.pth.tar")
    ckpt = torch.load(good, weights_only=False)
    state = ckpt["state_dict"]
    if case == "missing":
        return tmp_path / "nothing.pth.tar"
    if case == "garbage":
        path.write_bytes(b"\x00\x01 not a torch file " * 40)
    elif case == "truncated":
        path.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif case == "no_state_dict":
        torch.save({"epoch": 3, "lr": 1e-4}, path)
    elif case == "other_model":
        torch.save({"state_dict": {"encoder.weight": torch.zeros(2, 2)}}, path)
    elif case == "wrong_shape":
        state["module." + ("gcn." if kind == "hisrep" else "") + "gcbs.3.gc1.att"] = torch.zeros(48, 48)
        torch.save(ckpt, path)
    elif case == "fewer_stages":
        torch.save({**ckpt, "state_dict": {k: v for k, v in state.items() if ".gcbs.11." not in k}}, path)
    elif case == "more_stages":
        extra = {k.replace(".gcbs.11.", ".gcbs.12."): v for k, v in state.items() if ".gcbs.11." in k}
        torch.save({**ckpt, "state_dict": {**state, **extra}}, path)
    elif case == "pickled_code":
        marker = tmp_path / "ran"

        class Evil:
            def __reduce__(self):
                return (Path.touch, (marker,))

        torch.save({"state_dict": state, "hook": Evil()}, path)
    return path


BAD = {
    "missing": "no such",
    "garbage": "not a posecast",
    "truncated": "damaged",
    "no_state_dict": "no 'state_dict' of tensors",
    "other_model": "unknown keys",
    "wrong_shape": r"gcbs\.3\.gc1\.att has shape \(48, 48\)",
    "fewer_stages": "tensors missing",
    "more_stages": "unknown keys",
    "pickled_code": "nothing in it was run",
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("case", "message"), BAD.items())
def test_bad_checkpoint_is_one_line_naming_it(kind, case, message, tmp_path, capsys):
    path = _bad(kind, case, tmp_path)
    with pytest.raises(InputError, match=message) as err:
        import_model(kind, path, out=tmp_path / "run")
    assert str(path) in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "run").exists() and not (tmp_path / "ran").exists()
    assert main(["import", kind, str(path), "--out", str(tmp_path / "run2")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0]


@pytest.mark.parametrize("kind", KINDS)
def test_an_imported_run_evaluates_reports_renders_and_views(kind, small_h36m_store, tmp_path, capsys):
    protocol = KINDS[kind][2]
    run = tmp_path / "run"
    assert (
        main(["import", kind, str(_authors_checkpoint(kind, tmp_path / "ckpt_best.pth.tar")), "--out", str(run)]) == 0
    )
    (run / "eval").mkdir()
    result = run / "eval" / f"{protocol}.json"
    store = str(small_h36m_store)
    assert main(["evaluate", str(run), "--protocol", protocol, "--data", store, "--json", str(result)]) == 0
    scores = json.loads(result.read_text())
    assert scores["protocol"] == protocol and set(scores["actions"]) == {"walking", "eating"}
    assert all(np.isfinite(row["mpjpe"]) and row["mpjpe"] > 0 for row in scores["at_ms"].values())
    assert main(["report", str(run), "--protocol", protocol, "--layout", "3d", "--out", str(tmp_path / "rep")]) == 0
    png = tmp_path / "pred.png"
    args = ["--checkpoint", str(run), "--protocol", protocol, "--data", store, "--out", str(png)]
    assert main(["render", *args]) == 0 and png.stat().st_size > 0
    page = tmp_path / "view.html"
    assert main(["view", str(run), "--data", store, "--protocol", protocol, "--windows", "2", "--out", str(page)]) == 0
    assert page.stat().st_size > 0
