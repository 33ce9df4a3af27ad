"""The dataset registry: one entry per format, read by prepare, list, the motion-file inputs and the config.

"Adding a dataset is one entry plus tests": ``test_a_registered_toy_dataset_prepares_scores_and_views``
registers a made-up format and drives it through ``posecast prepare``, ``score`` and ``view``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.data.datasets import (
    Dataset,
    Layout,
    dataset_fps,
    get_dataset,
    list_datasets,
    matching_datasets,
    register_dataset,
    unregister_dataset,
)
from posecast.data.formats._common import read_table
from posecast.data.formats.bvh import write_bvh
from posecast.data.formats.bvh_dataset import BVH_DEFAULT_FPS
from posecast.data.motion import Motion
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.skeleton import SKELETON_NAMES, get_skeleton
from posecast.training.config import DataConfig
from posecast.viz.inputs import motion_clip, read_motion_file

FILE_DATASETS = [name for name in list_datasets() if get_dataset(name).reader is not None]

# ------------------------------------------------------------------------ a toy format, one entry

TOY_COLUMNS = 76  # a made-up layout: time stamp, root position, 24 SMPL exp-maps
TOY_FPS = 30.0


def read_toy(path) -> Motion:
    """``.txt`` rows ``time, x, y, z, 24 × exp-map``; the time column is dropped."""
    rows = read_table(path, columns=TOY_COLUMNS, key="frames")
    return Motion(
        expmap=rows[:, 4:].reshape(len(rows), 24, 3),
        trans=rows[:, 1:4],
        fps=TOY_FPS,
        skeleton="smpl",
        meta={"source": str(path)},
    )


TOY = Dataset(
    name="toy",
    reader=read_toy,
    skeleton="smpl",
    fps=TOY_FPS,
    source_fps=TOY_FPS,
    layouts=(Layout(TOY_COLUMNS, key="frames"),),
    options=("splits",),
    description="a test's made-up format",
)


@pytest.fixture
def toy():
    register_dataset(TOY)
    yield TOY
    unregister_dataset(TOY.name)


def toy_rows(rng: np.random.Generator, frames: int) -> np.ndarray:
    t = np.arange(frames)[:, None] / TOY_FPS
    angles = 0.4 * np.sin(2 * np.pi * rng.uniform(0.3, 1.0, size=72) * t + rng.uniform(0, 6, size=72))
    trans = np.cumsum(np.full((frames, 3), 0.01), axis=0)
    return np.concatenate([t, trans, angles], axis=1).astype(np.float32)


def write_toy(path: Path, rows: np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, rows, delimiter=",", fmt="%.7f")
    return path


def test_a_registered_toy_dataset_prepares_scores_and_views(toy, tmp_path, rng, capsys):
    raw = tmp_path / "raw"
    written = {
        split: write_toy(raw / split / f"take_{i}.txt", toy_rows(rng, 40 + 5 * i))
        for i, split in enumerate(("train", "validation", "test"))
    }
    assert "toy" in list_datasets() and matching_datasets(".txt", columns=TOY_COLUMNS) == [toy]

    # prepare: the entry's reader, skeleton and rate; the folders give the split
    store_dir = tmp_path / "store"
    assert main(["prepare", "toy", "--raw", str(raw), "--out", str(store_dir), "--no-progress"]) == 0
    assert "toy: 3 files -> 3 sequences" in capsys.readouterr().out
    store = MotionStore.open(store_dir)
    assert (store.dataset, store.skeleton, store.fps) == ("toy", "smpl", TOY_FPS)
    for split, path in written.items():
        (record,) = store.sequences(split)
        torch.testing.assert_close(np.array(store.poses(record)), read_toy(path).expmap)

    # score: windows of the store as predictions (raw exp-maps of every joint); pred == target scores 0
    (record,) = store.sequences("test")
    target = np.array(store.poses(record))[None, :30].reshape(1, 30, 72).astype(np.float32)
    pred = target.copy()
    pred[..., 3 * 1 : 3 * 1 + 3] += 0.3  # the left hip off by about 0.3 rad
    for name, guess in (("same", target), ("off", pred)):
        np.savez(tmp_path / f"{name}.npz", pred=guess, target=target)
        out = tmp_path / f"{name}.json"
        argv = ["score", "--protocol", "amass-spl", "--pred", str(tmp_path / f"{name}.npz"), "--rep", "expmap"]
        assert main([*argv, "--json", str(out)]) == 0
        capsys.readouterr()
        per_frame = json.loads(out.read_text())["per_frame"]
        errors = _numbers({k: v for k, v in per_frame.items() if k != "pck"})  # pck: a fraction of joints, 1 at best
        assert errors and (max(errors) < 1e-6 if name == "same" else max(errors) > 0.1)

    # view: the toy file's layout is detected from the registry and drawn on SMPL
    page = tmp_path / "view.html"
    assert main(["view", str(written["test"]), "--out", str(page)]) == 0
    data = _page_json(page.read_text())
    assert len(data["skeleton"]["joints"]) == get_skeleton("smpl").num_joints and data["fps"] == TOY_FPS
    assert [(w["seed_frames"], w["frames"]) for w in data["windows"]] == [(0, 50)]


def test_the_toy_dataset_is_gone_after_its_test():
    assert "toy" not in list_datasets()
    with pytest.raises(InputError, match="unknown dataset 'toy'; expected one of 3dpw, amass"):
        get_dataset("toy")


def _numbers(tree) -> list[float]:
    if isinstance(tree, dict):
        return [x for v in tree.values() for x in _numbers(v)]
    if isinstance(tree, list):
        return [x for v in tree for x in _numbers(v)]
    return [float(tree)] if isinstance(tree, (int, float)) and not isinstance(tree, bool) else []


def _page_json(html: str) -> dict:
    match = re.search(r'<script type="application/json" id="posecast-data">(.*?)</script>', html, re.S)
    return json.loads(match.group(1))


def test_a_second_entry_of_a_name_is_refused(toy):
    with pytest.raises(ValueError, match="dataset 'toy' is already registered"):
        register_dataset(TOY)
    with pytest.raises(ValueError, match="unknown prepare options"):
        Dataset(name="odd", reader=read_toy, skeleton="smpl", fps=30.0, options=("speed",))


def test_the_config_asks_the_registry_at_validation_time(toy):
    assert DataConfig(dataset="toy").dataset == "toy"  # registered after posecast.training.config was imported
    unregister_dataset("toy")
    with pytest.raises(InputError, match="data.dataset='toy'"):
        DataConfig(dataset="toy")
    register_dataset(TOY)  # the fixture removes it again


def test_list_datasets_shows_every_entry(toy, capsys):
    assert main(["list", "datasets"]) == 0
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()[1:]}
    assert list(rows) == list_datasets()
    for name, line in rows.items():
        entry = get_dataset(name)
        assert entry.rate() in line and (entry.skeleton or "the files'") in line
    assert f"{TOY_COLUMNS} values a frame (npz key 'frames')" in rows["toy"]


@pytest.mark.parametrize("name", list_datasets())
def test_prepare_refuses_the_options_a_dataset_does_not_take(name, tmp_path):
    entry = get_dataset(name)
    for option, value in (("splits", tmp_path), ("source_fps", 50.0), ("fps", 50.0), ("unit_joint", "knee")):
        if option not in entry.options:
            with pytest.raises(InputError, match=f"--{option.replace('_', '-')} is for .* only; {name} "):
                prepare(name, raw=tmp_path, out=tmp_path / "store", **{option: value})
    if entry.reader is None:
        with pytest.raises(InputError, match=f"{name} has no raw files to prepare"):
            prepare(name, raw=tmp_path, out=tmp_path / "store")


def _layout_cases():
    """(dataset, layout, suffix) for every fixed-width layout of every registered file dataset."""
    return [
        pytest.param(name, layout, suffix, id=f"{name}-{layout.columns}{suffix}")
        for name in FILE_DATASETS
        for layout in get_dataset(name).layouts
        if layout.columns is not None
        for suffix in layout.suffixes
    ]


@pytest.mark.parametrize(("name", "layout", "suffix"), _layout_cases())
def test_a_file_of_each_registered_layout_is_read_by_its_dataset(name, layout, suffix, tmp_path, files, rng):
    entry = get_dataset(name)
    table = files.smooth(rng, 40, layout.columns, scale=0.3)
    path = tmp_path / "S1" / f"walking_1{suffix}"  # a name every reader accepts
    files.npz(path, **{layout.key: table}) if suffix == ".npz" else files.txt(path, table)
    motion = read_motion_file(path)
    assert matching_datasets(suffix, columns=layout.columns, key=layout.key if suffix == ".npz" else None)[0] is entry
    assert motion.skeleton == entry.skeleton and motion.fps == entry.fps
    assert motion.num_frames == round(40 * entry.fps / (entry.source_fps or 120.0))  # AMASS: 120 Hz where not stored
    clip = motion_clip(path)  # drawn with the entry's preset
    assert clip.skeleton.name == entry.skeleton and clip.fps == entry.fps


def test_a_layout_no_dataset_registers_is_an_input_error(tmp_path, files, rng):
    path = files.txt(tmp_path / "odd.txt", files.smooth(rng, 5, TOY_COLUMNS))
    with pytest.raises(InputError, match=rf"odd.txt: {TOY_COLUMNS} values a frame match no registered dataset \(amass"):
        read_motion_file(path)


def test_toy_layout_is_read_while_registered(toy, tmp_path, rng):
    path = write_toy(tmp_path / "a.txt", toy_rows(rng, 12))
    motion = read_motion_file(path)
    assert motion.skeleton == "smpl" and motion.num_frames == 12 and motion.fps == TOY_FPS


def test_bvh_files_are_read_by_the_bvh_entry(tmp_path, capsys):
    skel = get_skeleton("cmu")
    path = write_bvh(tmp_path / "a.bvh", np.zeros((6, skel.num_joints, 3)), skeleton=skel, fps=120)
    assert [d.name for d in matching_datasets(".bvh")] == ["bvh"]
    assert read_motion_file(path).num_frames == 6 and get_dataset("bvh").fps is None
    assert f"default {BVH_DEFAULT_FPS:g}" in main_help("prepare", capsys)


def test_every_preset_skeleton_has_a_default_rate():
    # the frame rate of a predictions file of that skeleton (render, export, view)
    assert {name: dataset_fps(name) for name in SKELETON_NAMES} == {
        name: next(get_dataset(d).fps for d in list_datasets() if get_dataset(d).skeleton == name)
        for name in SKELETON_NAMES
    }
    assert all(dataset_fps(name) for name in SKELETON_NAMES)


def test_help_texts_name_the_registered_datasets(toy, capsys):
    detected = [name for name in FILE_DATASETS if get_dataset(name).layouts]  # what view/render/export read
    for command in ("prepare", "render", "export", "view"):
        text = main_help(command, capsys)
        assert all(name in text for name in (FILE_DATASETS if command == "prepare" else detected) + ["toy"]), command
    for name in SKELETON_NAMES:
        assert f"{name} {dataset_fps(name):g}" in main_help("render", capsys)


def main_help(command: str, capsys) -> str:
    capsys.readouterr()
    assert main([command, "--help"]) == 0
    return " ".join(capsys.readouterr().out.split())


def test_h36m_rows_under_any_name_are_viewed_but_not_prepared(tmp_path, files, rng):
    table = files.smooth(rng, 20, 99)
    path = files.txt(tmp_path / "raw" / "S1" / "clip.txt", table)
    motion = read_motion_file(path)  # the viewer needs only the frames
    assert (motion.skeleton, motion.num_frames, motion.fps) == ("h36m", 10, 25.0) and "subject" not in motion.meta
    np.testing.assert_allclose(motion.expmap, table[::2, 3:].reshape(10, 32, 3), atol=1e-6)  # 7 decimals of text
    with pytest.raises(InputError, match="clip.txt: not an H3.6M file name"):  # the split needs the subject
        prepare("h36m", raw=tmp_path / "raw", out=tmp_path / "store", progress=False)


@pytest.mark.parametrize("name", [n for n in FILE_DATASETS if any(layout.key for layout in get_dataset(n).layouts)])
def test_an_npz_array_of_another_width_is_refused_by_its_reader(name, tmp_path, files, rng):
    layout = next(layout for layout in get_dataset(name).layouts if layout.key)
    path = files.npz(tmp_path / "S1" / "walking_1.npz", **{layout.key: files.smooth(rng, 8, layout.columns + 1)})
    with pytest.raises(InputError, match=rf"walking_1.npz: expected .*values a frame.*got {layout.columns + 1}"):
        read_motion_file(path)


# ------------------------------------------------------------------------ the catalog and the raw files


def test_the_catalog_imports_every_module_that_registers_a_built_in_dataset():
    """datasets.py imports no format (no cycle); the catalog above the formats is what the registry loads."""
    from posecast.data import catalog

    package = Path(catalog.__file__).parent
    registering = {
        path.relative_to(package).with_suffix("").as_posix().replace("/", ".")
        for path in package.rglob("*.py")
        if "register_dataset(" in path.read_text() and path.name != "datasets.py"
    }
    assert {m.__name__.removeprefix("posecast.data.") for m in catalog.BUILT_IN_MODULES} == registering


RAW = [name for name in list_datasets() if get_dataset(name).raw_files is not None]


@pytest.mark.parametrize("name", RAW)
def test_a_raw_folder_is_read_where_its_dataset_entry_says(name, tmp_path, files, rng):
    """The protocols that score a raw folder find each sequence through ``Dataset.raw_files``, and its reader
    reads the first of those files: the layout of a release is spelled once, beside its reader."""
    entry = get_dataset(name)
    action = entry.actions[0]
    paths = entry.raw_files(tmp_path, split="test", subject=5, action=action, subaction=1)
    assert all(path.is_relative_to(tmp_path) and action in path.name for path in paths)
    files.txt(paths[0], files.smooth(rng, 40, entry.layouts[0].columns, scale=0.3))
    assert entry.reader(paths[0]).num_frames == round(40 * entry.fps / entry.source_fps)
