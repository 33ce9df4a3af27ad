"""AMASS and 3DPW 3D-joint benchmarks (docs/datasets.md#amass-3d): splits by sub-dataset, int(rate // 25) strides,
the raw-length skip, windows of 50 + 25 every 5 frames, MPJPE over joints 4..21 of smpl_p3d0, against computations
written out here."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast import api
from posecast.cli import main
from posecast.data.prepare import prepare
from posecast.data.splits import hash_split
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.evaluation.samples import protocol_samples
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton

#: an independent copy of the published skeleton constants, kept beside the repository (not in it): where it is
#: present, the presets are checked against it
REFERENCE_SKELETONS = Path(__file__).resolve().parents[2].parent / "shared" / "spec" / "skeletons.json"
PACKAGE_SKELETONS = Path(__file__).resolve().parents[2] / "src" / "posecast" / "skeleton" / "skeletons.json"
ACCAD = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "amass_accad_body66"


def _p3d0() -> dict:
    source = REFERENCE_SKELETONS if REFERENCE_SKELETONS.exists() else PACKAGE_SKELETONS
    return json.loads(source.read_text())["smpl_p3d0"]


def ang2joint_mm(expmap: np.ndarray) -> np.ndarray:
    """(T, 22, 3) axis-angles → (T, 22, 3) mm, written out joint by joint as the authors' ang2joint: 4×4 transforms
    ``G_j = G_parent @ [R_j | J_j − J_parent]``, ``G_0 = [R_0 | J_0]`` with the root rotation set to zero."""
    spec = _p3d0()
    rest, parents = np.asarray(spec["rest_joint_locations_m"]), spec["parents"]
    expmap = np.array(expmap, dtype=np.float64)
    expmap[:, 0] = 0  # remove global rotation
    rot = expmap_to_rotmat(torch.as_tensor(expmap)).numpy()
    out = np.zeros(expmap.shape)
    for t in range(len(expmap)):
        transforms = []
        for j, p in enumerate(parents):
            local = np.eye(4)
            local[:3, :3] = rot[t, j]
            local[:3, 3] = rest[j] - (rest[p] if p >= 0 else 0)
            transforms.append(local if p < 0 else transforms[p] @ local)
            out[t, j] = transforms[j][:3, 3]
    return 1000.0 * out


def test_smpl_p3d0_positions_are_the_authors_fk_in_mm():
    skeleton = get_skeleton("smpl_p3d0")
    assert skeleton.position_joints == tuple(range(4, 22))
    expmap = np.random.default_rng(1).normal(scale=0.7, size=(4, 22, 3))
    positions = skeleton.positions_mm(expmap_to_rotmat(torch.as_tensor(expmap)))
    assert_close(positions, torch.as_tensor(ang2joint_mm(expmap)), rtol=1e-9, atol=1e-6)


def _amass_file(path: Path, frames: int, rate: float, seed: int) -> np.ndarray:
    poses = np.random.default_rng(seed).normal(scale=0.3, size=(frames, 156))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, poses=poses, trans=np.zeros((frames, 3)), mocap_framerate=np.array(rate))
    return poses


@pytest.fixture
def amass_raw(tmp_path):
    """A folder of AMASS sub-datasets; BMLrub holds the test files of the hand-computed windows."""
    raw = tmp_path / "raw"
    files = {
        "BMLrub/s1/a_poses.npz": (400, 120.0),  # stride 4 → 100 frames → starts 0, 5, ..., 25
        "BMLrub/s1/b_poses.npz": (330, 100.0),  # stride 4 → 83 frames (25 fps, labelled 30) → 0, 5
        "BMLrub/s1/c_poses.npz": (160, 60.0),  # stride 2 → 80 frames → 0, 5
        "BMLrub/s1/d_poses.npz": (74, 120.0),  # raw length < 75: skipped
        "BMLrub/s1/e_poses.npz": (290, 120.0),  # 73 frames: kept, but no window
        "ACCAD/s2/f_poses.npz": (400, 120.0),  # train
        "SFU/s3/g_poses.npz": (200, 120.0),  # validation
        "Unlisted/s4/h_poses.npz": (200, 120.0),  # in no list: left out
    }
    poses = {
        name: _amass_file(raw / name, frames, rate, seed) for seed, (name, (frames, rate)) in enumerate(files.items())
    }
    return raw, poses


def test_amass_3d_windows_are_the_hand_computed_ones(amass_raw, tmp_path):
    raw, poses = amass_raw
    report = prepare("amass-3d", raw=raw, out=tmp_path / "store", progress=False)
    assert (report.dropped_short, report.unmatched) == (1, 1)
    store = MotionStore.open(tmp_path / "store")
    assert [r.name for r in store.sequences("train")] == ["ACCAD/s2/f_poses"]
    assert [r.name for r in store.sequences("validation")] == ["SFU/s3/g_poses"]
    test = store.sequences("test")
    assert [(r.name, r.length) for r in test] == [
        ("BMLrub/s1/a_poses", 100),
        ("BMLrub/s1/b_poses", 83),
        ("BMLrub/s1/c_poses", 80),
        ("BMLrub/s1/e_poses", 73),
    ]
    samples = protocol_samples(store, "amass-3d")
    expected = [("a", 4, s) for s in range(0, 26, 5)] + [("b", 4, 0), ("b", 4, 5), ("c", 2, 0), ("c", 2, 5)]
    assert samples.seed.shape == (len(expected), 50, 22, 3) and samples.target.shape == (len(expected), 25, 22, 3)
    for n, (name, stride, start) in enumerate(expected):
        frames = poses[f"BMLrub/s1/{name}_poses.npz"][::stride, :66].reshape(-1, 22, 3)[start : start + 75]
        window = np.concatenate([samples.seed[n], samples.target[n]])
        assert_close(window, frames.astype(np.float32))


def test_user_lists_assign_sub_datasets_and_validate_on_test(amass_raw, tmp_path):
    raw, _ = amass_raw
    prepare("amass-3d", raw=raw, out=tmp_path / "store", train_sets="BMLrub,SFU", test_sets=["ACCAD"], progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert {r.name.split("/")[0] for r in store.sequences("train")} == {"BMLrub", "SFU"}
    assert [r.name for r in store.sequences("test")] == ["ACCAD/s2/f_poses"]
    assert store.index["split_aliases"] == {"validation": "test"}
    with pytest.raises(InputError, match="'ACCAD' is listed for both train and test"):
        prepare("amass-3d", raw=raw, out=tmp_path / "other", train_sets="ACCAD", test_sets="ACCAD", progress=False)
    with pytest.raises(InputError, match="--train-sets is for amass and amass-3d only; h36m does not take it"):
        prepare("h36m", raw=raw, out=tmp_path / "other", train_sets="ACCAD", progress=False)


#: per dataset: the store's joints, the strides of a 120 Hz and a 60 Hz file (amass: to 60 fps; amass-3d: rate // 25)
SUB_DATASET_STORES = {"amass": (24, 2, 1), "amass-3d": (22, 4, 2)}


@pytest.fixture
def two_sub_datasets(tmp_path):
    """ACCAD: a staged body-66 copy (no frame rate: 120 Hz); BMLrub: the same frames as a full 156-value
    archive at 120 Hz, and a 60 Hz archive. Returns the raw folder and each file's (T, 66) body values."""
    raw = tmp_path / "raw"
    rng = np.random.default_rng(4)
    full = rng.normal(scale=0.3, size=(400, 156))
    slow = rng.normal(scale=0.3, size=(380, 156))
    (raw / "ACCAD" / "s1").mkdir(parents=True)
    (raw / "BMLrub" / "s2").mkdir(parents=True)
    np.savez(raw / "ACCAD" / "s1" / "a_poses.npz", poses=full[:, :66].astype(np.float32))
    np.savez(raw / "BMLrub" / "s2" / "a_poses.npz", poses=full, mocap_framerate=np.array(120.0))
    np.savez(
        raw / "BMLrub" / "s2" / "b_poses.npz", poses=slow, mocap_framerate=np.array(60.0), trans=np.zeros((380, 3))
    )
    body = {"ACCAD/s1/a_poses": full[:, :66], "BMLrub/s2/a_poses": full[:, :66], "BMLrub/s2/b_poses": slow[:, :66]}
    return raw, body


@pytest.mark.parametrize("dataset", sorted(SUB_DATASET_STORES))
def test_prepare_assigns_sub_datasets_by_name_and_records_each_files_rate(dataset, two_sub_datasets, tmp_path):
    raw, body = two_sub_datasets
    joints, fast, slow = SUB_DATASET_STORES[dataset]
    report = prepare(dataset, raw=raw, out=tmp_path / "store", train_sets="ACCAD", test_sets="BMLrub", progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert [r.name for r in store.sequences("train")] == ["ACCAD/s1/a_poses"]
    assert [r.name for r in store.sequences("test")] == ["BMLrub/s2/a_poses", "BMLrub/s2/b_poses"]
    assert store.split_aliases == {"validation": "test"}  # no validation sets: validate on the test sets
    rates = {r.name: (r.source_fps, r.stride, r.source_frames) for r in store.records}
    assert rates == {
        "ACCAD/s1/a_poses": (120.0, fast, 400),  # a body-66 copy stores no rate: the ACCAD default
        "BMLrub/s2/a_poses": (120.0, fast, 400),
        "BMLrub/s2/b_poses": (60.0, slow, 380),
    }
    for record in store.records:  # every stride-th frame of the 22 body joints; the hands (smpl 22, 23) zero
        stride = rates[record.name][1]
        expected = np.zeros((len(body[record.name][::stride]), joints, 3), np.float32)
        expected[:, :22] = body[record.name][::stride].reshape(-1, 22, 3)
        assert_close(np.array(store.poses(record)), expected)
    assert_close(np.array(store.poses(0)), np.array(store.poses(1)))  # a body-66 copy reads as its full archive
    assert f"source rates: 120 Hz ×2 (stride {fast}), 60 Hz ×1" in "\n".join(report.lines())


def test_the_default_split_of_amass_is_spl_s_and_of_amass_3d_the_papers_lists(two_sub_datasets, tmp_path):
    raw, _ = two_sub_datasets
    prepare("amass-3d", raw=raw, out=tmp_path / "3d", progress=False)
    by_split = {s: [r.name for r in MotionStore.open(tmp_path / "3d").sequences(s)] for s in ("train", "test")}
    assert by_split == {"train": ["ACCAD/s1/a_poses"], "test": ["BMLrub/s2/a_poses", "BMLrub/s2/b_poses"]}
    # docs/datasets.md#amass: no lists, no split folders: the hash split
    prepare("amass", raw=raw, out=tmp_path / "spl", progress=False)
    store = MotionStore.open(tmp_path / "spl")
    assert {r.name: r.split for r in store.records} == {
        name: hash_split(name + ".npz", seed=0)
        for name in ("ACCAD/s1/a_poses", "BMLrub/s2/a_poses", "BMLrub/s2/b_poses")
    }


def test_split_lists_and_sub_datasets_together_are_refused(two_sub_datasets, tmp_path):
    raw, _ = two_sub_datasets
    with pytest.raises(InputError, match="--splits and --test-sets both assign the splits"):
        prepare("amass", raw=raw, out=tmp_path / "store", splits=tmp_path, test_sets="BMLrub", progress=False)
    assert not (tmp_path / "store").exists()


def test_prepare_help_says_which_command_prepares_which_benchmark(capsys):
    assert main(["prepare", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    benchmarks = "for the 3D-joint benchmarks of HisRepItself/siMLPe: `posecast prepare amass-3d`"
    assert f"{benchmarks}, its default splits are the papers' lists" in text
    assert "amass AMASS for SPL's rotation protocol amass-spl" in text


@pytest.mark.parametrize(
    ("prepared", "protocol", "right"), [("amass", "amass-3d", "amass-3d"), ("amass-3d", "amass-spl", "amass")]
)
def test_a_protocol_refuses_the_other_amass_store_naming_the_command_it_needs(
    prepared, protocol, right, two_sub_datasets, tmp_path
):
    raw, _ = two_sub_datasets
    prepare(prepared, raw=raw, out=tmp_path / "store", train_sets="ACCAD", test_sets="BMLrub", progress=False)
    with pytest.raises(InputError) as err:
        api.baseline("zero-velocity", protocol=protocol, data=tmp_path / "store")
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(tmp_path / "store"))
    assert f"a store of `posecast prepare {prepared}`" in message and f"`posecast prepare {right}` prepares" in message


def _zero_velocity_by_hand(poses66: np.ndarray) -> np.ndarray:
    """MPJPE (mm) per target frame of zero-velocity, written out: every 4th frame, FK, windows every 5, joints 4..21."""
    positions = ang2joint_mm(poses66[::4].reshape(-1, 22, 3))
    errors = []
    for start in range(0, len(positions) - 75 + 1, 5):
        last_seed, target = positions[start + 49], positions[start + 50 : start + 75]
        errors.append(np.linalg.norm(target[:, 4:22] - last_seed[4:22], axis=-1).mean(-1))
    return np.mean(errors, axis=0)


@pytest.mark.skipif(not ACCAD.is_dir(), reason=f"the staged ACCAD files are not at {ACCAD}")
def test_zero_velocity_on_a_real_accad_file_matches_the_written_out_computation(tmp_path):
    source = sorted((ACCAD / "test").rglob("*.npz"))[0]
    raw = tmp_path / "raw" / "test" / source.parent.name
    raw.mkdir(parents=True)
    (raw / source.name).write_bytes(source.read_bytes())
    prepare("amass-3d", raw=tmp_path / "raw", out=tmp_path / "store", test_sets="test", progress=False)
    result = api.baseline("zero-velocity", protocol="amass-3d", data=tmp_path / "store")
    with np.load(source) as archive:
        expected = _zero_velocity_by_hand(archive["poses"])
    assert_close(np.asarray(result["per_frame"]["mpjpe"]), expected, rtol=1e-5, atol=1e-3)
    assert result["per_frame"]["mpjpe"] == result["per_frame"]["mpjpe18"]  # the 18 scored joints are the headline
    assert result["horizons_ms"] == [80, 160, 320, 400, 560, 720, 880, 1000]  # printed as the papers print them


def test_a_model_trained_on_amass_3d_scores_on_3dpw_3d_without_retraining(amass_raw, tmp_path, write_3dpw):
    raw, _ = amass_raw
    prepare("amass-3d", raw=raw, out=tmp_path / "amass", train_sets="BMLrub", test_sets="ACCAD", progress=False)
    rng = np.random.default_rng(3)
    write_3dpw(tmp_path / "pw" / "test" / "walk.pkl", [rng.normal(scale=0.2, size=(200, 72))] * 2)
    prepare("3dpw", raw=tmp_path / "pw", out=tmp_path / "3dpw", progress=False)
    run = tmp_path / "run"
    api.train(
        "amass3d/simlpe-cpu",
        data=tmp_path / "amass",
        out=run,
        overrides=["model.simlpe.blocks=2", "train.max_steps=2", "data.batch_size=4"],
        progress=False,
    )
    for protocol, store in (("amass-3d", "amass"), ("3dpw-3d", "3dpw")):
        result = api.evaluate(run, protocol=protocol, data=tmp_path / store)
        assert result["protocol"] == protocol and len(result["per_frame"]["mpjpe"]) == 25
    assert result["n_samples"] == 2 * len(range(0, 100 - 75 + 1, 5))  # two people, 100 frames at 30 fps each


@pytest.mark.parametrize("baseline", ["zero-velocity", "constant-velocity"])
def test_3dpw_3d_baselines_match_the_written_out_computation(baseline, tmp_path, write_3dpw):
    t = np.arange(190)[:, None] / 60.0
    people = [0.4 * np.sin(2 * np.pi * (0.3 + 0.02 * np.arange(72)) * t + k) for k in range(2)]
    write_3dpw(tmp_path / "pw" / "test" / "walk.pkl", people)
    prepare("3dpw", raw=tmp_path / "pw", out=tmp_path / "store", progress=False)
    result = api.baseline(baseline, protocol="3dpw-3d", data=tmp_path / "store")
    errors = []
    for poses in people:  # every 2nd frame, the first 22 of 24 joints, ang2joint FK, windows every 5
        positions = ang2joint_mm(poses[::2].reshape(-1, 24, 3)[:, :22])[:, 4:22]
        for start in range(0, len(positions) - 75 + 1, 5):
            last, before = positions[start + 49], positions[start + 48]
            steps = np.arange(1, 26)[:, None, None] * (baseline == "constant-velocity")
            pred = last + steps * (last - before)
            errors.append(np.linalg.norm(positions[start + 50 : start + 75] - pred, axis=-1).mean(-1))
    assert result["n_samples"] == len(errors) == 2 * 5  # 95 frames a person: starts 0, 5, ..., 20
    assert_close(np.asarray(result["per_frame"]["mpjpe"]), np.mean(errors, axis=0), rtol=1e-5, atol=1e-3)
