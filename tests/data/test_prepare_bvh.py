"""``posecast prepare bvh``: a folder of BVH files sharing one skeleton → a store that records it."""

from __future__ import annotations

import json

import numpy as np
import pytest
import roma
import torch

from posecast.cli import main
from posecast.data.formats.bvh import read_bvh, write_bvh
from posecast.data.prepare import prepare
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import Skeleton, resolve_skeleton

# A tiny CMU-like hierarchy (names as in CMU's BVH conversion), offsets in "cm".
NAMES = (
    "Hips",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "Spine",
    "Head",
    "LeftArm",
    "RightArm",
)
PARENTS = (-1, 0, 1, 2, 0, 4, 5, 0, 7, 7, 7)
OFFSETS = (
    (0, 0, 0),
    (9, -3, 0),
    (0, -40, 0),
    (0, -38, 4),
    (-9, -3, 0),
    (0, -40, 0),
    (0, -38, 4),
    (0, 10, 0),
    (0, 30, 0),
    (15, 25, 0),
    (-15, 25, 0),
)
THIGH = 40.0  # |OFFSET of LeftLeg|: the first leg bone, hip → knee
SOURCE_FPS = 120.0
FRAMES = 400  # 200 at 60 fps: one 180-frame bvh-spl test window a sequence


def cmu_like(offsets=OFFSETS, names=NAMES) -> Skeleton:
    return Skeleton(
        name="cmu-like",
        joint_names=names,
        parents=PARENTS,
        offsets=offsets,
        major_joints=tuple(range(1, len(names))),
        composition="right",
    )


def motion(seed: int, frames: int = FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """Smooth local axis-angles (T, J, 3) and root positions (T, 3) in file units."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None, None] / SOURCE_FPS
    expmap = 0.6 * np.sin(
        2 * np.pi * rng.uniform(0.3, 1.2, (1, len(NAMES), 3)) * t + rng.uniform(0, 6, (1, len(NAMES), 3))
    )
    trans = np.cumsum(np.full((frames, 3), 0.1), axis=0) + np.array([0.0, 90.0, 0.0])
    return expmap, trans


def hand_written(path, expmap: np.ndarray, trans: np.ndarray) -> None:
    """The same hierarchy written by hand: 'Yrotation Xrotation Zrotation', root positions last."""
    lines, children = ["HIERARCHY"], {j: [c for c, p in enumerate(PARENTS) if p == j] for j in range(len(NAMES))}

    def block(j: int, pad: str) -> None:
        kind = "ROOT" if j == 0 else "JOINT"
        lines.extend([f"{pad}{kind} {NAMES[j]}", f"{pad}{{", f"{pad}  OFFSET {' '.join(map(str, OFFSETS[j]))}"])
        channels = (
            "6 Yrotation Xrotation Zrotation Xposition Yposition Zposition"
            if j == 0
            else "3 Yrotation Xrotation Zrotation"
        )
        lines.append(f"{pad}  CHANNELS {channels}")
        for c in children[j]:
            block(c, pad + "  ")
        if not children[j]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET 0 1 0", f"{pad}  }}"])
        lines.append(f"{pad}}}")

    block(0, "")
    order = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]  # this hierarchy is already depth-first
    angles = torch.rad2deg(roma.rotmat_to_euler("YXZ", expmap_to_rotmat(torch.as_tensor(expmap)))).numpy()
    rows = [np.concatenate([angles[t, 0], trans[t], angles[t, order[1:]].ravel()]) for t in range(len(expmap))]
    lines += ["MOTION", f"Frames: {len(rows)}", f"Frame Time: {1 / SOURCE_FPS:.8f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in rows]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def bvh_dir(tmp_path):
    """Four files of one skeleton (one hand-written with another channel order) and split lists."""
    raw = tmp_path / "raw"
    for k, name in enumerate(["01/01_01", "01/01_02", "02/02_01"]):
        expmap, trans = motion(k)
        write_bvh(raw / f"{name}.bvh", expmap, skeleton=cmu_like(), fps=SOURCE_FPS, trans=trans, rotation_order="ZYX")
    hand_written(raw / "02" / "02_02.bvh", *motion(3))
    lists = tmp_path / "splits"
    lists.mkdir()
    (lists / "training_fnames.txt").write_text("01/01_01.bvh\n01/01_02.bvh\n")
    (lists / "validation_fnames.txt").write_text("02/02_01.bvh\n")
    (lists / "test_fnames.txt").write_text("02/02_02.bvh\n")
    return raw, lists


def rotmats(x) -> torch.Tensor:
    return expmap_to_rotmat(torch.as_tensor(np.array(x), dtype=torch.float64))


def test_store_records_frames_fps_and_skeleton(bvh_dir, tmp_path, capsys):
    raw, lists = bvh_dir
    assert (
        main(
            [
                "prepare",
                "bvh",
                "--raw",
                str(raw),
                "--out",
                str(tmp_path / "store"),
                "--splits",
                str(lists),
                "--no-progress",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "unit = OFFSET of 'LeftLeg'" in printed and "source rates: 120 Hz ×4 (stride 2) -> 60 fps" in printed
    store = MotionStore.open(tmp_path / "store")
    assert [(r.stride, r.source_frames) for r in store.records] == [(2, FRAMES)] * 4
    assert [r.source_fps for r in store.records] == pytest.approx([SOURCE_FPS] * 4)  # 1 / the file's Frame Time
    assert store.dataset == "bvh" and store.skeleton == "bvh" and store.fps == 60.0
    assert [len(store.sequences(s)) for s in ("train", "validation", "test")] == [2, 1, 1]
    assert all(r.length == FRAMES // 2 for r in store.records)
    assert store.info["unit_joint"] == "LeftLeg" and store.info["unit_length"] == pytest.approx(THIGH)

    skel = store.skeleton_object()
    assert skel.joint_names == NAMES and skel.parents == PARENTS and skel.composition == "right"
    assert skel.major_joints == tuple(range(1, len(NAMES)))
    expected = np.array(OFFSETS, dtype=np.float64) / THIGH
    np.testing.assert_allclose(np.array(skel.offsets), expected, atol=1e-6)
    assert np.linalg.norm(skel.offsets[2]) == pytest.approx(1.0)  # thigh units
    assert resolve_skeleton(json.loads((tmp_path / "store" / "index.json").read_text())["skeleton_spec"]) == skel

    # every 2nd source frame, as rotations; the hand-written YXZ file reads back the same way
    for record in store.records:
        expmap, trans = motion(["01/01_01", "01/01_02", "02/02_01", "02/02_02"].index(record.name))
        torch.testing.assert_close(rotmats(store.poses(record)), rotmats(expmap[::2]), atol=1e-4, rtol=0)
        np.testing.assert_allclose(store.trans(record), trans[::2] / THIGH, atol=1e-5)


def test_options_major_joints_fps_and_unit_joint(bvh_dir, tmp_path):
    raw, _ = bvh_dir
    report = prepare(
        "bvh",
        raw=raw,
        out=tmp_path / "store",
        fps=30,
        major_joints=["Head", "LeftLeg", "LeftUpLeg"],
        unit_joint="Spine",
        progress=False,
    )
    store = MotionStore.open(tmp_path / "store")
    assert store.fps == 30.0 and all(r.length == FRAMES // 4 for r in store.records)
    skel = store.skeleton_object()
    assert skel.major_joints == (1, 2, 8)  # hierarchy order, whatever order they were given in
    assert np.linalg.norm(skel.offsets[7]) == pytest.approx(1.0)  # Spine's OFFSET is the unit now
    assert sum(report.sequences.values()) == 4  # no lists: the hash split places every file
    with pytest.raises(InputError, match="'Neck'"):
        prepare("bvh", raw=raw, out=tmp_path / "bad", major_joints=["Neck"], progress=False)
    with pytest.raises(InputError, match="root 'Hips'"):
        prepare("bvh", raw=raw, out=tmp_path / "bad", major_joints=["Hips", "Head"], progress=False)
    with pytest.raises(InputError, match="bvh only"):
        prepare("amass", raw=raw, out=tmp_path / "bad", fps=30, progress=False)


@pytest.mark.parametrize("change, joint", [("offset", "RightLeg"), ("name", "RightLeg")])
def test_a_file_with_another_hierarchy_is_refused(bvh_dir, tmp_path, change, joint):
    raw, _ = bvh_dir
    offsets, names = list(OFFSETS), list(NAMES)
    if change == "offset":
        offsets[5] = (0, -42, 0)
    else:
        names[5] = "RightKnee"
    odd = raw / "03" / "03_01.bvh"
    write_bvh(odd, motion(5)[0], skeleton=cmu_like(tuple(offsets), tuple(names)), fps=SOURCE_FPS)
    with pytest.raises(InputError, match=joint) as err:
        prepare("bvh", raw=raw, out=tmp_path / "store", progress=False)
    assert str(odd) in str(err.value) and "one hierarchy" in str(err.value)
    assert not (tmp_path / "store").exists()


TINY_YAML = """\
model: {backbone: rnn, head: spl, rnn: {cell: gru, hidden: 16, num_layers: 1, embed: 8}, spl: {hidden: 4}}
data: {dataset: bvh, representation: rotmat, normalization: std, seed_frames: 20, target_frames: 10, batch_size: 4}
train: {max_steps: 4, validate_every: 2, checkpoint_every: 2, log_every: 2, patience: 0, num_workers: 0,
  device: cpu, seed: 0}
eval: {protocol: bvh-spl, validation_frames: 10}
"""


def test_train_evaluate_and_predict_on_a_bvh_store(bvh_dir, tmp_path, capsys):
    from posecast.evaluation.runner import evaluate_forecaster
    from posecast.forecaster import Forecaster

    raw, lists = bvh_dir
    store_dir, run = tmp_path / "store", tmp_path / "run"
    prepare("bvh", raw=raw, out=store_dir, splits=lists, progress=False)
    (tmp_path / "tiny.yaml").write_text(TINY_YAML)
    assert (
        main(["train", str(tmp_path / "tiny.yaml"), "--data", str(store_dir), "--out", str(run), "--no-progress"]) == 0
    )
    scored = json.loads((run / "eval" / "bvh-spl.json").read_text())
    assert scored["n_samples"] == 1 and len(scored["per_frame"]["joint_angle"]) == 60

    forecaster = Forecaster.load(run)  # the checkpoint carries the store's skeleton
    store = MotionStore.open(store_dir)
    assert forecaster.skeleton == store.skeleton_object()
    seed = torch.from_numpy(store.gather([0, 1], np.array([0, 5]), 20))  # (2, 20, J, 3)
    pred = forecaster.predict(seed, 7)
    assert pred.shape == (2, 7, len(NAMES) - 1, 3, 3) and torch.isfinite(pred).all()
    assert evaluate_forecaster(forecaster, store, "bvh-spl")["until"] == scored["until"]
    with pytest.raises(InputError, match="bvh-spl"):
        evaluate_forecaster(forecaster, store, "amass-spl")  # amass-spl stays SMPL-only
    assert main(["evaluate", str(run), "--protocol", "bvh-spl", "--data", str(store_dir)]) == 0
    assert "bvh-spl" in capsys.readouterr().out
    assert main(["render", "--checkpoint", str(run), "--data", str(store_dir), "--out", str(tmp_path / "p.png")]) == 0
    assert (
        main(
            [
                "export",
                "bvh",
                "--checkpoint",
                str(run),
                "--data",
                str(store_dir),
                "--out",
                str(tmp_path / "p.bvh"),
                "--scale",
                str(THIGH),
            ]
        )
        == 0
    )
    exported = read_bvh(tmp_path / "p.bvh", match_preset=False)
    assert exported.joint_names == NAMES and exported.num_frames == 120 + 60 and exported.fps == pytest.approx(60)
    np.testing.assert_allclose(exported.offsets[1:], np.array(OFFSETS[1:]), atol=1e-4)  # back in file units


def _folders(tmp_path, layout: dict[str, list[str]]):
    raw = tmp_path / "folders"
    for k, (split, name) in enumerate((s, n) for s, names in layout.items() for n in names):
        expmap, trans = motion(k, frames=200)
        write_bvh(raw / split / f"{name}.bvh", expmap, skeleton=cmu_like(), fps=SOURCE_FPS, trans=trans)
    return raw


def test_a_validation_folder_gives_the_validation_split(tmp_path):
    """train/, validation/ and test/ folders give the three splits; validation/ is not ignored."""
    raw = _folders(tmp_path, {"train": ["a", "b"], "validation": ["c"], "test": ["d"]})
    prepare("bvh", raw=raw, out=tmp_path / "store")
    store = MotionStore.open(tmp_path / "store")
    assert [r.name for r in store.sequences("validation")] == ["validation/c"]
    assert {r.name for r in store.sequences("train")} == {"train/a", "train/b"}


def test_train_and_test_folders_always_leave_a_validation_file(tmp_path):
    raw = _folders(tmp_path, {"train": ["a", "b", "c"], "test": ["d"]})
    report = prepare("bvh", raw=raw, out=tmp_path / "store")
    store = MotionStore.open(tmp_path / "store")
    assert len(store.sequences("validation")) == 1 and len(store.sequences("train")) == 2
    assert any(note.startswith("validation: train/") for note in report.notes)
    single = _folders(tmp_path / "one", {"train": ["a"], "test": ["d"]})
    with pytest.raises(InputError, match="add a validation/ folder"):
        prepare("bvh", raw=single, out=tmp_path / "store1")


def test_split_lists_without_validation_are_refused_before_training(bvh_dir, tmp_path):
    raw, lists = bvh_dir
    (lists / "validation_fnames.txt").write_text("")
    (lists / "training_fnames.txt").write_text("01/01_01.bvh\n01/01_02.bvh\n02/02_01.bvh\n")
    with pytest.raises(InputError, match="no validation file"):
        prepare("bvh", raw=raw, out=tmp_path / "store", splits=lists)
