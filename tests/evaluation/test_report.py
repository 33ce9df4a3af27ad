import csv
import json

import numpy as np
import pytest
import roma
import torch

from posecast.cli import main
from posecast.errors import InputError
from posecast.evaluation import score
from posecast.evaluation.report import comparison_table, group_runs, load_run


def _result(noise: float, seed: int) -> dict:
    gen = torch.Generator().manual_seed(seed)
    target = roma.random_rotmat((4, 60, 15), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(noise * torch.randn(4, 60, 15, 3, generator=gen, dtype=torch.float64))
    return score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", rep="rotmat")


def _write_run(folder, preset, seed, result):
    (folder / "eval").mkdir(parents=True)
    (folder / "eval" / "amass-spl.json").write_text(json.dumps({**result, "preset": preset, "seed": seed}))
    return folder


def test_seeds_of_a_preset_give_mean_and_std(tmp_path):
    a, b, c = _result(0.1, 0), _result(0.1, 1), _result(0.3, 2)
    runs = [
        load_run(_write_run(tmp_path / "a", "amass/rnn-spl", 0, a)),
        load_run(_write_run(tmp_path / "b", "amass/rnn-spl", 1, b)),
        load_run(_write_run(tmp_path / "c", "amass/rnn", 0, c)),
    ]
    groups = group_runs(runs)
    assert list(groups) == ["amass/rnn-spl (seeds 0, 1)", "amass/rnn (seed 0)"]
    header, rows = comparison_table(groups, layout="long")
    assert header[:4] == ["model", "Euler 600", "Euler 800", "Euler 1000"]
    ja = [a["until"]["60"]["joint_angle"], b["until"]["60"]["joint_angle"]]
    col = header.index("Joint angle 1000")
    assert rows[0][col] == f"{np.mean(ja):.3f} ± {np.std(ja, ddof=1):.3f}"  # the sample std (n − 1)
    assert rows[1][col] == f"{c['until']['60']['joint_angle']:.3f}"
    short_header, _ = comparison_table(groups, layout="short")
    assert "PCK (AUC) 400" in short_header


def test_report_errors(tmp_path):
    with pytest.raises(InputError, match="no evaluation result"):
        load_run(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    with pytest.raises(InputError, match="invalid JSON"):
        load_run(bad)
    r = _result(0.1, 0)
    other = dict(r, protocol="h36m-srnn")
    (tmp_path / "x.json").write_text(json.dumps(r))
    (tmp_path / "y.json").write_text(json.dumps(other))
    with pytest.raises(InputError, match="different protocols"):
        group_runs([load_run(tmp_path / "x.json"), load_run(tmp_path / "y.json")])


def test_report_cli_writes_markdown_csv_latex_and_curves(tmp_path, capsys):
    run = _write_run(tmp_path / "run", "amass/rnn-spl", 0, _result(0.1, 0))
    out = tmp_path / "report"
    assert main(["report", str(run), "--out", str(out)]) == 0
    for name in ("report.md", "report-long.csv", "report-short.tex", "pck.png", "errors.png"):
        assert (out / name).is_file(), name
    md = (out / "report.md").read_text()
    assert "| amass/rnn-spl (seed 0) |" in md and "PCK (AUC) 1000" in md
    assert r"\begin{tabular}" in (out / "report-long.tex").read_text()
    assert main(["report", str(tmp_path / "missing")]) == 2


def test_layout_must_fit_the_protocol(tmp_path):
    run = load_run(_write_run(tmp_path / "a", "amass/rnn", 0, _result(0.1, 0)))
    with pytest.raises(InputError, match="does not fit protocol amass-spl"):
        comparison_table(group_runs([run]), layout="h36m")


def test_h36m_table_keeps_only_actions_every_run_scored(tmp_path):
    gen = torch.Generator().manual_seed(0)
    target = roma.random_rotmat((4, 25, 21), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.1 * torch.randn(4, 25, 21, 3, generator=gen, dtype=torch.float64))
    flat = lambda x: x.flatten(-3).numpy()  # noqa: E731
    both = score(
        flat(pred),
        flat(target),
        protocol="h36m-srnn",
        rep="rotmat",
        actions=np.array(["walking", "walking", "eating", "eating"]),
    )
    walk = score(
        flat(pred[:2]), flat(target[:2]), protocol="h36m-srnn", rep="rotmat", actions=np.array(["walking", "walking"])
    )
    for name, result in (("a.json", both), ("b.json", walk)):
        (tmp_path / name).write_text(json.dumps(result))
    header, rows = comparison_table(
        group_runs([load_run(tmp_path / "a.json"), load_run(tmp_path / "b.json")]), layout="h36m"
    )
    # one row per model and action (Table 6 has 44 columns in one row otherwise), the horizons as columns
    assert header == ["model", "action", "80", "160", "320", "400"]
    assert [row[1] for row in rows] == ["walking", "average", "walking", "average"]
    assert rows[0][2] == f"{both['srnn_euler']['walking'][1]:.3f}"
    assert rows[1][2:] == rows[0][2:]  # the average of the one action every run scored


def test_csv_has_mean_and_std_columns_and_paths_print_clean(tmp_path, capsys):
    """CSV cells are numbers (no "x ± y" strings); `--out DIR/` prints DIR/report.md."""
    a, b = _result(0.1, 0), _result(0.1, 1)
    runs = [_write_run(tmp_path / "a", "amass/rnn-spl", 0, a), _write_run(tmp_path / "b", "amass/rnn-spl", 1, b)]
    single = _write_run(tmp_path / "c", "amass/rnn", 0, _result(0.3, 2))
    out = tmp_path / "report"
    assert main(["report", *map(str, runs), str(single), "--out", f"{out}/"]) == 0
    assert f"wrote {out}/report.md" in capsys.readouterr().out and "//" not in str(out)
    caption, *lines = (out / "report-long.csv").read_text().splitlines()
    assert (
        caption
        == "# values until t (sums; PCK as AUC); mean ± sample standard deviation (n − 1) over the seeds a row names"
    )
    header, *rows = csv.reader(lines)  # the labels hold commas ("seeds 0, 1"): quoted
    assert header[:3] == ["model", "Euler 600 mean", "Euler 600 std"] and "±" not in "".join(lines)
    spl, rnn = (dict(zip(header, row)) for row in rows)
    assert spl["model"] == "amass/rnn-spl (seeds 0, 1)"
    ja = [a["until"]["60"]["joint_angle"], b["until"]["60"]["joint_angle"]]
    assert float(spl["Joint angle 1000 mean"]) == pytest.approx(np.mean(ja))
    assert float(spl["Joint angle 1000 std"]) == pytest.approx(np.std(ja, ddof=1))
    assert rnn["Joint angle 1000 std"] == ""  # one run: no std
    md = (out / "report.md").read_text()
    assert "**sum**" in md and "radians" in md and "lower is better" in md and "thigh units" in md


def test_report_help_names_the_files_it_writes(capsys):
    assert main(["report", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "report-<layout>.csv" in text and "report.csv" not in text.replace("report-<layout>.csv", "")
