"""``posecast report`` over run folders: seeds grouped only where configs agree, rows labelled by what differs,
repeated seeds flagged, ``--label``; the tables say what their values are and which actions the average covers."""

from __future__ import annotations

import json

import numpy as np
import pytest
import roma
import torch
import yaml

from posecast.cli import main
from posecast.data.datasets import get_dataset
from posecast.data.formats.h36m import H36M_ACTIONS
from posecast.errors import InputError
from posecast.evaluation import score
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.report import (
    NOT_RESULT_KEYS,
    comparison_table,
    group_runs,
    load_run,
    repeated_seeds,
    table_caption,
)


def _amass_result(noise: float, seed: int) -> dict:
    gen = torch.Generator().manual_seed(seed)
    target = roma.random_rotmat((2, 60, 15), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(noise * torch.randn(2, 60, 15, 3, generator=gen, dtype=torch.float64))
    return score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", rep="rotmat")


def _config(seed: int = 0, lr: float = 3e-4, **changes) -> dict:
    """A resolved config as `posecast train` writes it: nested sections."""
    config = {
        "name": "amass/simlpe-cpu",
        "data": {"store": "/data/a", "representation": "rotmat", "seed_frames": 120},
        "model": {"backbone": "rnn", "rnn": {"hidden": 64}, "spl": {"hidden": 8}},
        "train": {"seed": seed, "lr": lr, "log_every": 50, "num_workers": 0, "device": "auto", "max_steps": 10},
        "eval": {"protocol": "amass-spl"},
    }
    for key, value in changes.items():
        section, name = key.split("__")
        config[section][name] = value
    return config


def _run(folder, config: dict, result: dict):
    """A run folder as training leaves it: config.yaml and eval/amass-spl.json."""
    (folder / "eval").mkdir(parents=True)
    (folder / "config.yaml").write_text(yaml.safe_dump(config))
    seed = config["train"]["seed"]
    payload = {**result, "run": str(folder), "preset": config["name"], "seed": seed}
    (folder / "eval" / "amass-spl.json").write_text(json.dumps(payload))
    return folder


def _ja(groups, label: str) -> str:
    header, rows = comparison_table(groups, layout="long")
    return {row[0]: row[header.index("Joint angle 1000")] for row in rows}[label]


def test_runs_that_differ_in_lr_are_rows_of_their_own(tmp_path):
    """Runs whose configs differ (lr=3e-4, lr=3e-3) are rows of their own, never averaged into one "mean ± std"."""
    a, b = _amass_result(0.1, 0), _amass_result(0.5, 1)
    runs = [
        load_run(_run(tmp_path / "a", _config(seed=0, lr=3e-4), a)),
        load_run(_run(tmp_path / "b", _config(seed=0, lr=3e-3), b)),
    ]
    groups = group_runs(runs)
    assert list(groups) == ["amass/simlpe-cpu lr=0.0003 (seed 0)", "amass/simlpe-cpu lr=0.003 (seed 0)"]
    assert _ja(groups, "amass/simlpe-cpu lr=0.003 (seed 0)") == f"{b['until']['60']['joint_angle']:.3f}"  # one run
    assert repeated_seeds(groups) == []


@pytest.mark.parametrize("key", NOT_RESULT_KEYS)
def test_seeds_group_across_keys_that_do_not_change_results(tmp_path, key):
    section, name = key.split(".")
    other = {"store": "/elsewhere", "log_every": 7, "num_workers": 3, "device": "cpu", "checkpoint_every": 9}[name]
    a, b = _amass_result(0.1, 0), _amass_result(0.2, 1)
    runs = [
        load_run(_run(tmp_path / "a", _config(seed=0), a)),
        load_run(_run(tmp_path / "b", _config(seed=1, **{f"{section}__{name}": other}), b)),
    ]
    groups = group_runs(runs)
    assert list(groups) == ["amass/simlpe-cpu (seeds 0, 1)"]
    ja = [a["until"]["60"]["joint_angle"], b["until"]["60"]["joint_angle"]]
    assert _ja(groups, "amass/simlpe-cpu (seeds 0, 1)") == f"{np.mean(ja):.3f} ± {np.std(ja, ddof=1):.3f}"


def test_labels_name_every_differing_key_and_spell_out_ambiguous_ones(tmp_path):
    r = _amass_result(0.1, 0)
    base = _config()
    wide = _config(lr=1e-3)
    wide["model"]["rnn"]["hidden"] = 128
    wide["model"]["spl"]["hidden"] = 16  # two keys named "hidden": their full names
    groups = group_runs([load_run(_run(tmp_path / "a", base, r)), load_run(_run(tmp_path / "b", wide, r))])
    assert list(groups) == [
        "amass/simlpe-cpu model.rnn.hidden=64 model.spl.hidden=8 train.lr=0.0003 (seed 0)",
        "amass/simlpe-cpu model.rnn.hidden=128 model.spl.hidden=16 train.lr=0.001 (seed 0)",
    ]


def test_same_config_and_seed_is_counted_once_flagged_in_the_table_and_a_warning(tmp_path, capsys):
    r0, r1, r2 = _amass_result(0.1, 0), _amass_result(0.5, 1), _amass_result(0.2, 2)
    configs = (("a", 5, r0), ("b", 5, r1), ("c", 6, r2))
    folders = [_run(tmp_path / name, _config(seed=seed), r) for name, seed, r in configs]
    groups = group_runs([load_run(f) for f in folders])
    label = "amass/simlpe-cpu (seeds 5, 6) [seed 5 ×2, counted once]"
    assert list(groups) == [label]
    # the repeat of seed 5 (b) is not a third seed: the mean and the std are those of a and c
    ja = [r0["until"]["60"]["joint_angle"], r2["until"]["60"]["joint_angle"]]
    assert _ja(groups, label) == f"{np.mean(ja):.3f} ± {np.std(ja, ddof=1):.3f}"
    (line,) = repeated_seeds(groups)
    assert str(folders[0]) in line and str(folders[1]) in line and "seed 5" in line and "counted once" in line
    assert main(["report", *map(str, folders)]) == 0
    captured = capsys.readouterr()
    assert "warning" in captured.err and "a repeat, not another seed" in captured.err
    assert label in captured.out


def test_label_names_a_run_and_refuses_one_name_for_different_configs(tmp_path, capsys):
    r = _amass_result(0.1, 0)
    a = _run(tmp_path / "a", _config(lr=3e-4), r)
    b = _run(tmp_path / "b", _config(lr=3e-3), r)
    assert main(["report", str(a), str(b), "--label", f"{b}=big lr"]) == 0
    out = capsys.readouterr().out
    rows = [line.split("  ")[0] for line in out.splitlines() if line.startswith(("amass/", "big"))]
    # the other run alone under its preset: nothing to tell apart; the seeds follow the user's label too
    assert rows[:2] == ["amass/simlpe-cpu (seed 0)", "big lr (seed 0)"]
    with pytest.raises(InputError, match="names runs whose configs differ .*train.lr"):
        group_runs([load_run(a, label="mine"), load_run(b, label="mine")])
    assert main(["report", str(a), "--label", "nothing=x"]) == 2
    assert "--label" in capsys.readouterr().err


def test_result_files_without_a_config_keep_grouping_by_preset(tmp_path):
    r0, r1 = _amass_result(0.1, 0), _amass_result(0.1, 1)
    files = []
    for seed, r in enumerate((r0, r1)):
        files.append(tmp_path / f"{seed}.json")
        files[-1].write_text(json.dumps({**r, "preset": "amass/rnn", "seed": seed}))
    assert list(group_runs([load_run(f) for f in files])) == ["amass/rnn (seeds 0, 1)"]
    # a run's own eval file finds the run's config
    run = _run(tmp_path / "run", _config(), r0)
    assert load_run(run / "eval" / "amass-spl.json").config["train.lr"] == 3e-4


def _h36m_3d_run(folder, actions: list[str], seed: int):
    rng = np.random.default_rng(seed)
    target = rng.normal(0, 300, size=(2 * len(actions), 25, 32, 3))
    names = np.repeat(actions, 2)
    result = score(target + rng.normal(0, 5, size=target.shape), target, protocol="h36m-3d-256", actions=names)
    (folder / "eval").mkdir(parents=True)
    (folder / "eval" / "h36m-3d-256.json").write_text(json.dumps({**result, "preset": "h36m3d/x", "seed": seed}))
    return folder


def test_3d_report_states_metric_unit_joints_and_the_actions_its_average_covers(tmp_path):
    """An 11-action average says so in the table itself (md, CSV, LaTeX, the printed table)."""
    actions = list(H36M_ACTIONS[:11])
    run = _h36m_3d_run(tmp_path / "run", actions, 0)
    assert main(["report", str(run), "--out", str(tmp_path / "rep")]) == 0
    skipped = ", ".join(H36M_ACTIONS[11:])
    expected = f"MPJPE (mm, all 32 joints) per action; the average covers 11 of 15 actions (skipped: {skipped})"
    assert f"{expected}." in (tmp_path / "rep" / "report.md").read_text()
    assert (tmp_path / "rep" / "report-3d.csv").read_text().splitlines()[0] == f"# {expected}"
    assert rf"\caption{{{expected.replace('_', chr(92) + '_')}}}" in (tmp_path / "rep" / "report-3d.tex").read_text()


def test_every_per_action_protocol_counts_its_datasets_actions():
    for protocol in PROTOCOLS.values():
        actions = get_dataset(protocol.dataset).actions
        header = ["model", "action", "80"]
        rows = [["m", actions[0], "1"], ["m", "average", "1"]] if actions else []
        caption = table_caption(protocol.name, header, rows)
        if actions:
            assert f"covers 1 of {len(actions)} actions" in caption
    assert len(get_dataset("h36m").actions) == 15 and len(get_dataset("cmu").actions) == 8


def test_euler_table_has_an_average_row_over_the_actions_every_run_scored(tmp_path):
    gen = torch.Generator().manual_seed(0)
    target = roma.random_rotmat((4, 25, 21), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.1 * torch.randn(4, 25, 21, 3, generator=gen, dtype=torch.float64))
    actions = np.array(["walking", "walking", "eating", "eating"])
    result = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="h36m-srnn", actions=actions)
    (tmp_path / "r.json").write_text(json.dumps(result))
    header, rows = comparison_table(group_runs([load_run(tmp_path / "r.json")]), layout="h36m")
    assert [row[1] for row in rows] == ["walking", "eating", "average"]
    at_80 = np.mean([result["srnn_euler"][a][1] for a in ("walking", "eating")])  # protocol: 80 ms is index 1
    assert rows[2][2] == f"{at_80:.3f}"
    assert table_caption("h36m-srnn", header, rows).endswith(
        "the average covers 2 of 15 actions (skipped: "
        + ", ".join(a for a in H36M_ACTIONS if a not in ("walking", "eating"))
        + ")"
    )


def test_runs_without_a_common_action_are_refused(tmp_path):
    a = _h36m_3d_run(tmp_path / "a", ["walking"], 0)
    b = _h36m_3d_run(tmp_path / "b", ["eating"], 1)
    with pytest.raises(InputError, match="no action in common"):
        comparison_table(group_runs([load_run(a), load_run(b)]), layout="3d")


def test_a_rows_curves_are_the_mean_over_its_seeds(tmp_path):
    """The figures draw what the table's means are of, not the first seed alone."""
    from posecast.evaluation.report import _mean_curves

    a, b = _amass_result(0.1, 0), _amass_result(0.5, 1)
    runs = [load_run(_run(tmp_path / "a", _config(seed=0), a)), load_run(_run(tmp_path / "b", _config(seed=1), b))]
    ((label, members),) = group_runs(runs).items()
    curves = _mean_curves(members)["per_frame"]
    for metric in ("euler", "joint_angle", "positional"):
        expected = (np.array(a["per_frame"][metric]) + np.array(b["per_frame"][metric])) / 2
        np.testing.assert_allclose(curves[metric], expected, rtol=1e-12)
    rho = next(iter(a["per_frame"]["pck"]))
    expected = (np.array(a["per_frame"]["pck"][rho]) + np.array(b["per_frame"]["pck"][rho])) / 2
    np.testing.assert_allclose(curves["pck"][rho], expected, rtol=1e-12)
