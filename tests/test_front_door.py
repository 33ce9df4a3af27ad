"""The front door ``posecast.<name>``: every name exists and is documented, importing it starts no torch, and a
first day's work (list, prepare, train, load, evaluate, score, create a model) runs through it on small data."""

from __future__ import annotations

import inspect
import random
import subprocess
import sys

import numpy as np
import pytest
import torch

import posecast
from posecast.data.synthetic import write_synthetic_store
from posecast.errors import InputError

#: the synthetic preset shrunk to seconds of CPU
TINY = [
    "model.rnn.hidden=16",
    "model.rnn.embed=8",
    "model.spl.hidden=4",
    "train.max_steps=4",
    "train.validate_every=2",
    "train.checkpoint_every=2",
    "train.device=cpu",
]


@pytest.mark.parametrize("name", posecast.__all__)
def test_every_name_exists_is_callable_and_documented(name):
    value = getattr(posecast, name)
    assert callable(value), name
    doc = inspect.getdoc(value) or ""
    assert len(doc.split()) >= 8, f"posecast.{name} has no docstring worth the name: {doc!r}"
    assert name in dir(posecast)


def test_the_front_door_names_what_a_first_day_needs():
    expected = {"list_models", "list_protocols", "list_datasets", "list_presets", "create_model", "load"}
    assert expected | {"evaluate", "score", "train", "prepare"} == set(posecast.__all__)


def test_importing_and_listing_start_no_torch():
    code = (
        "import sys, posecast\n"
        "names = [getattr(posecast, n) for n in posecast.__all__]\n"  # resolving a name imports no torch either
        "listed = [posecast.list_models(), posecast.list_protocols(), posecast.list_datasets(), "
        "posecast.list_presets()]\n"
        "print(all(listed), [m for m in ('torch', 'roma', 'matplotlib') if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True []"


def test_the_listings_are_the_registries():
    from posecast.config import list_presets
    from posecast.data.datasets import list_datasets
    from posecast.evaluation.protocols import list_protocols
    from posecast.models import list_models

    assert posecast.list_models() == sorted(list_models())
    assert posecast.list_protocols() == list_protocols() and "amass-spl" in posecast.list_protocols()
    assert posecast.list_datasets() == list_datasets() and "synthetic" in posecast.list_datasets()
    assert posecast.list_presets() == list_presets() and "synthetic/rnn-spl" in posecast.list_presets()


def _global_rng_states():
    return random.getstate(), np.random.get_state(), torch.get_rng_state()


def _assert_same_rng(before, after):
    assert before[0] == after[0], "Python's random state moved"
    for a, b in zip(before[1], after[1]):
        np.testing.assert_array_equal(a, b, err_msg="NumPy's global random state moved")
    assert torch.equal(before[2], after[2]), "torch's global random state moved"


def test_create_model_builds_a_registered_model_and_a_seed_fixes_its_weights():
    before = _global_rng_states()
    a = posecast.create_model("rnn", skeleton="smpl", rep="rotmat", seed=3, rnn={"hidden": 16})
    b = posecast.create_model("rnn", skeleton="smpl", rep="rotmat", seed=3, rnn={"hidden": 16})
    _assert_same_rng(before, _global_rng_states())  # a seeded build leaves the caller's stream alone
    wide = posecast.create_model("rnn", skeleton="smpl", rep="rotmat", seed=3, rnn={"hidden": 32})
    assert isinstance(a, torch.nn.Module)
    assert sum(p.numel() for p in a.parameters()) < sum(p.numel() for p in wide.parameters())  # options apply
    for key, value in a.state_dict().items():
        torch.testing.assert_close(value, b.state_dict()[key], rtol=0, atol=0, msg=key)
    seed = torch.zeros(2, 5, a.feature_size)
    assert a.predict(seed, 3).shape == (2, 3, a.feature_size)
    with pytest.raises(InputError, match="no-such-model'; expected one of"):
        posecast.create_model("no-such-model")


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny synthetic run trained through ``posecast.train``, and the caller's RNG states around it."""
    root = tmp_path_factory.mktemp("front")
    store = root / "store"
    write_synthetic_store(store, num_sequences=12, seed=0, length=200)
    random.seed(11)
    np.random.seed(11)
    torch.manual_seed(11)
    before = _global_rng_states()
    fit = posecast.train("synthetic/rnn-spl", TINY, data=store, out=root / "run", evaluate=False, progress=False)
    return {
        "root": root,
        "store": store,
        "run": root / "run",
        "fit": fit,
        "before": before,
        "after": _global_rng_states(),
    }


def test_train_leaves_the_callers_random_state_unchanged(trained):
    assert trained["fit"].step == 4
    _assert_same_rng(trained["before"], trained["after"])


def test_load_and_evaluate_take_a_forecaster_or_its_run_and_agree(trained):
    forecaster = posecast.load(trained["run"])
    assert type(forecaster).__name__ == "Forecaster" and forecaster.skeleton.name == "smpl"
    by_object = posecast.evaluate(forecaster, protocol="amass-spl", data=trained["store"])
    by_path = posecast.evaluate(trained["run"], protocol="amass-spl", data=trained["store"])
    assert by_object["n_samples"] > 0
    assert by_object["until"] == by_path["until"]  # two paths to one number
    with pytest.raises(TypeError, match="a Forecaster or the path"):
        posecast.evaluate(42, protocol="amass-spl", data=trained["store"])


def test_score_is_zero_for_the_truth_and_grows_with_the_error():
    from posecast.rotations import expmap_to_rotmat

    gen = torch.Generator().manual_seed(0)
    target = expmap_to_rotmat(0.3 * torch.randn(3, 24, 15, 3, generator=gen, dtype=torch.float64))
    noisy = target @ expmap_to_rotmat(0.05 * torch.randn(3, 24, 15, 3, generator=gen, dtype=torch.float64))
    flat = lambda x: x.reshape(3, 24, -1).numpy()  # noqa: E731
    exact = posecast.score(flat(target), flat(target), protocol="amass-spl", skeleton="smpl", rep="rotmat")
    off = posecast.score(flat(noisy), flat(target), protocol="amass-spl", skeleton="smpl", rep="rotmat")
    assert exact["until"]["24"]["joint_angle"] == pytest.approx(0.0, abs=1e-6)
    assert off["until"]["24"]["joint_angle"] > 0.01


def test_prepare_converts_a_raw_folder_into_a_store(tmp_path):
    from posecast.data.store import MotionStore

    rng = np.random.default_rng(0)
    for split, k in (("train", 0), ("validation", 1), ("test", 2)):
        (tmp_path / "raw" / split / "A").mkdir(parents=True)
        np.savez(
            tmp_path / "raw" / split / "A" / f"a_{k}_poses.npz",
            poses=rng.normal(scale=0.2, size=(400, 156)),
            trans=np.zeros((400, 3)),
            mocap_framerate=np.array(120.0),
            betas=np.zeros(16),
            gender="female",
        )
    report = posecast.prepare("amass", raw=tmp_path / "raw", out=tmp_path / "store", progress=False)
    store = MotionStore.open(tmp_path / "store")
    assert report.files == 3 and store.dataset == "amass" and store.fps == 60
    assert sum(store.lengths) == 3 * 200  # 400 frames at 120 Hz → 200 at 60 fps
