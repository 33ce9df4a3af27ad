"""Shared fixtures: the real datasets (skipped where absent), small H3.6M and CMU data made here, one torch thread."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.data.prepare import prepare

torch.set_num_threads(1)  # the CI machine has 2 cores; tests stay predictable and light


def _datasets_root() -> Path:
    env = os.environ.get("POSECAST_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[1].parent / "shared" / "datasets"


@pytest.fixture(scope="session")
def datasets_dir() -> Path:
    """The real motion-capture folder (../shared/datasets or $POSECAST_DATA); skips where absent."""
    root = _datasets_root()
    if not root.is_dir():
        pytest.skip(f"real datasets not found at {root} (set POSECAST_DATA to the shared/datasets folder)")
    return root


@pytest.fixture(scope="session")
def h36m_dir(datasets_dir: Path) -> Path:
    path = datasets_dir / "h36m_expmap"
    if not (path / "S5").is_dir():
        pytest.skip(f"H3.6M exp-map copy not found at {path}")
    return path


def _smooth(rng: np.random.Generator, frames: int, columns: int, scale: float = 0.4) -> np.ndarray:
    t = np.arange(frames)[:, None] / 50.0
    freq, phase = rng.uniform(0.2, 1.0, columns), rng.uniform(0, 2 * np.pi, columns)
    return (scale * np.sin(2 * np.pi * freq * t + phase)).astype(np.float32)


def _write(path: Path, table: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, table, delimiter=",", fmt="%.7f")


@pytest.fixture(scope="session")
def small_h36m(tmp_path_factory) -> Path:
    """S1, S5, S6 and S11, walking and eating, subactions 1 and 2: 420–450 frames at 50 fps (210–225 at 25)."""
    raw = tmp_path_factory.mktemp("h36m") / "raw"
    rng = np.random.default_rng(7)
    for subject in (1, 5, 6, 11):
        for action in ("walking", "eating"):
            for sub in (1, 2):
                _write(raw / f"S{subject}" / f"{action}_{sub}.txt", _smooth(rng, 420 + 10 * sub + 2 * subject, 99))
    return raw


@pytest.fixture(scope="session")
def small_h36m_store(small_h36m, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("h36m-store") / "store"
    prepare("h36m", raw=small_h36m, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def small_cmu(tmp_path_factory) -> Path:
    """Li et al.'s layout: train/{walking,running}/*_1..2 and test/{walking,running}/*_1, 240–260 frames at 120 Hz."""
    raw = tmp_path_factory.mktemp("cmu") / "raw"
    rng = np.random.default_rng(8)
    for split, count in (("train", 2), ("test", 1)):
        for action in ("walking", "running"):
            for k in range(1, count + 1):
                _write(raw / split / action / f"{action}_{k}.txt", _smooth(rng, 240 + 10 * k, 117))
    return raw


@pytest.fixture(scope="session")
def small_cmu_store(small_cmu, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cmu-store") / "store"
    prepare("cmu", raw=small_cmu, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def small_amass3d_store(tmp_path_factory) -> Path:
    """An ``amass-3d`` store of smooth 120 Hz files: ACCAD trains, SFU validates, BMLrub tests (the papers' lists,
    docs/datasets.md#amass-3d)."""
    raw = tmp_path_factory.mktemp("amass3d-raw")
    rng = np.random.default_rng(10)
    for k, subset in enumerate(("ACCAD", "ACCAD", "SFU", "BMLrub", "BMLrub")):
        path = raw / subset / "s1" / f"m{k}_poses.npz"
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, poses=_smooth(rng, 480, 156), mocap_framerate=np.array(120.0))
    out = tmp_path_factory.mktemp("amass3d-store") / "store"
    prepare("amass-3d", raw=raw, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def small_3dpw_store(tmp_path_factory) -> Path:
    """A ``3dpw`` store of two smooth 60 Hz people a split (pickles of numpy arrays, as 3DPW's ``poses_60Hz``)."""
    import pickle

    raw = tmp_path_factory.mktemp("3dpw-raw")
    rng = np.random.default_rng(11)
    for split in ("train", "validation", "test"):
        (raw / split).mkdir()
        people = [_smooth(rng, 240, 72).astype(np.float64) for _ in range(2)]
        (raw / split / "walk.pkl").write_bytes(pickle.dumps({"poses_60Hz": people}, protocol=4))
    out = tmp_path_factory.mktemp("3dpw-store") / "store"
    prepare("3dpw", raw=raw, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def fk_by_hand():
    """``fk(expmap (T, J, 3), skeleton_name) -> (T, J, 3)`` for every preset: docs/protocols/mpjpe.md#positions
    written out joint by joint from skeletons.json — the root's rotation and position removed, the dataset's own
    offsets (H3.6M mm, CMU LTD units, SMPL's rest joints in m as mm), composed as the preset's ``composition`` says."""
    import json
    from importlib import resources

    from posecast.rotations import expmap_to_rotmat

    presets = json.loads((resources.files("posecast.skeleton") / "skeletons.json").read_text())

    def offsets_mm(spec: dict) -> np.ndarray:
        if "rest_joint_locations_m" in spec:  # SMPL: bones are the differences of the rest joints
            rest = 1000.0 * np.asarray(spec["rest_joint_locations_m"])
            return np.stack([rest[j] - rest[p] if p >= 0 else 0 * rest[j] for j, p in enumerate(spec["parents"])])
        return np.asarray(spec["bone_offsets_mm"] if "bone_offsets_mm" in spec else spec["bone_offsets_ltd"])

    def fk(expmap: np.ndarray, skeleton: str) -> np.ndarray:
        spec = presets[skeleton]
        offsets = offsets_mm(spec)
        local = expmap_to_rotmat(torch.as_tensor(expmap, dtype=torch.float64)).numpy()
        glob, pos = np.zeros_like(local), np.zeros(local.shape[:-1])
        for j, p in enumerate(spec["parents"]):
            if p < 0:
                glob[:, j] = np.eye(3)
            elif spec["composition"].startswith("right"):  # column vectors: G_j = G_p R_j, p_j = p_p + G_p o_j
                glob[:, j] = glob[:, p] @ local[:, j]
                pos[:, j] = glob[:, p] @ offsets[j] + pos[:, p]
            else:  # row vectors: G_j = R_j G_p, p_j = p_p + o_j G_p
                glob[:, j] = local[:, j] @ glob[:, p]
                pos[:, j] = offsets[j] @ glob[:, p] + pos[:, p]
        return pos

    return fk


def write_videopose3d(path: Path, data: dict) -> Path:
    """A VideoPose3D positions file: one member ``positions_3d``, the pickled dict in a 0-d object array."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, positions_3d=np.array(data, dtype=object))
    return path


def moving_positions(rng: np.random.Generator, frames: int, joints: int, *, fps: float = 60.0) -> np.ndarray:
    """(frames, joints, 3) float32 joint positions in metres: a body ~0.3 m across whose joints sway (0.05–0.15 m,
    0.2–0.6 Hz) while the whole drifts, so that a joint's root-relative motion grows over a second or two."""
    t = np.arange(frames)[:, None, None] / fps
    rest = rng.normal(scale=0.3, size=(1, joints, 3))
    sway = rng.uniform(0.05, 0.15, (1, joints, 3)) * np.sin(
        2 * np.pi * rng.uniform(0.2, 0.6, (1, joints, 3)) * t + rng.uniform(0, 2 * np.pi, (1, joints, 3))
    )
    return (rest + sway + 0.5 * t).astype(np.float32)


@pytest.fixture(scope="session")
def small_humaneva_store(tmp_path_factory) -> Path:
    """A ``humaneva`` store of a HumanEva-I-shaped file: train Train/S1 (two chunks), test Validate/S1–S2 (12 windows
    of 15 + 60 frames: 7, 3, 2), the excluded take Validate/S3 'Walking 1 chunk4'."""
    rng = np.random.default_rng(21)
    data = {
        "Train/S1": {
            "Walking 1 chunk0": moving_positions(rng, 200, 15),
            "Jog 1 chunk0": moving_positions(rng, 150, 15),
        },
        "Validate/S1": {
            "Walking 1 chunk0": moving_positions(rng, 180, 15),
            "Box 1 chunk0": moving_positions(rng, 120, 15),
        },
        "Validate/S2": {"Gestures 1 chunk0": moving_positions(rng, 100, 15)},
        "Validate/S3": {"Walking 1 chunk4": moving_positions(rng, 90, 15)},
    }
    raw = write_videopose3d(tmp_path_factory.mktemp("humaneva-raw") / "data_3d_humaneva15.npz", data)
    out = tmp_path_factory.mktemp("humaneva-store") / "store"
    prepare("humaneva", raw=raw, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def small_h36m_positions_store(tmp_path_factory) -> Path:
    """An ``h36m-positions`` store of a ``data_3d_h36m.npz``-shaped file (32 joints, 50 Hz): train S1, test S9 and
    S11 (3 windows of 25 + 100 frames each of their three sequences)."""
    rng = np.random.default_rng(22)
    data = {
        subject: {name: moving_positions(rng, 200, 32, fps=50.0) for name in names}
        for subject, names in (
            ("S1", ("Walking", "Eating 1")),
            ("S9", ("Walking 1", "Phoning")),
            ("S11", ("Eating",)),
        )
    }
    raw = write_videopose3d(tmp_path_factory.mktemp("h36m-positions-raw") / "data_3d_h36m.npz", data)
    out = tmp_path_factory.mktemp("h36m-positions-store") / "store"
    prepare("h36m-positions", raw=raw, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def humaneva_store(datasets_dir: Path, tmp_path_factory) -> Path:
    """The staged HumanEva-I file (VideoPose3D's data_3d_humaneva15.npz) prepared as a store; skips where absent."""
    raw = datasets_dir / "humaneva15" / "data_3d_humaneva15.npz"
    if not raw.is_file():
        pytest.skip(f"HumanEva-I positions not found at {raw}")
    out = tmp_path_factory.mktemp("humaneva-staged") / "store"
    prepare("humaneva", raw=raw, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def positions_files():
    """The writers above, for tests: ``positions_files.write(path, {subject: {sequence: (T, J, 3)}})``,
    ``positions_files.motion(rng, frames, joints, fps=60.0)``."""
    from types import SimpleNamespace

    return SimpleNamespace(write=write_videopose3d, motion=moving_positions)


@pytest.fixture(scope="session")
def tiny_stars():
    """A builder of a STARS network of HumanEva-I's frames (15 → 60) with tiny widths and random weights (seed 0): a
    stochastic model of 50 futures a window that runs in milliseconds."""
    from posecast.data.normalization import Normalizer
    from posecast.forecaster import Forecaster
    from posecast.models import build_model, model_config

    def build() -> Forecaster:
        options = {"dct_n": 4, "t_his": 15, "t_pred": 60, "channels": [4, 3, 4, 3, 6, 3, 4], "latent_hidden": 2}
        cfg = model_config(backbone="stars", stars=options)
        torch.manual_seed(0)
        model = build_model(cfg, skeleton="humaneva15", rep="xyz").eval()
        with torch.no_grad():  # a latent that is not collapsed: the noise matters
            model.e_logvar_2.bias.fill_(0.0)
        return Forecaster(model, model_config=cfg, skeleton="humaneva15", rep="xyz", normalizer=Normalizer.identity(42))

    return build
