import pytest
import torch

from posecast.data.normalization import fit_normalizer
from posecast.data.store import MotionStore
from posecast.errors import InputError
from posecast.forecaster import Forecaster
from posecast.models import build_model, model_config


@pytest.fixture(params=["rotmat", "quat", "expmap"])
def forecaster(request, synthetic_store):
    store = MotionStore.open(synthetic_store)
    cfg = model_config(
        backbone="rnn",
        head="spl",
        rnn={"cell": "gru", "hidden": 16, "embed": 8},
        spl={"variant": "sparse", "hidden": 4},
    )
    torch.manual_seed(0)
    model = build_model(cfg, skeleton="smpl", rep=request.param)
    normalizer = fit_normalizer(store, rep=request.param, mode="std")
    return Forecaster(
        model,
        model_config=cfg,
        skeleton="smpl",
        rep=request.param,
        normalizer=normalizer,
        meta={"dataset": "synthetic"},
    )


def _seed(synthetic_store, n=3, frames=20):
    store = MotionStore.open(synthetic_store)
    return torch.from_numpy(store.gather([0, 1, 2][:n], [0, 5, 9][:n], frames))


def test_save_load_round_trip_gives_identical_predictions(forecaster, synthetic_store, tmp_path):
    seed = _seed(synthetic_store)
    before = forecaster.predict(seed, 7)
    forecaster.save(tmp_path / "f.pt")
    loaded = Forecaster.load(tmp_path / "f.pt")
    torch.testing.assert_close(loaded.predict(seed, 7), before, rtol=0, atol=0)
    assert loaded.rep == forecaster.rep and loaded.meta == {"dataset": "synthetic"}
    assert loaded.model_config == forecaster.model_config


def test_shapes_and_raw_representation(forecaster, synthetic_store):
    seed = _seed(synthetic_store)
    rot = forecaster.predict(seed, 5)
    raw = forecaster.predict_features(seed, 5, batch_size=2)  # two batches
    assert rot.shape == (3, 5, 15, 3, 3)
    assert raw.shape == (3, 5, 15 * {"rotmat": 9, "quat": 4, "expmap": 3}[forecaster.rep])
    if forecaster.rep == "rotmat":
        torch.testing.assert_close(rot.flatten(-2), raw.unflatten(-1, (15, 9)))


def test_the_seed_must_match_the_skeleton(forecaster):
    with pytest.raises(InputError, match=r"\(N, T, 24, 3\)"):
        forecaster.predict(torch.zeros(2, 10, 32, 3), 3)


def test_load_a_run_folder_and_reject_other_files(tiny_config, tmp_path):
    from posecast.training.experiment import build_trainer

    trainer, forecaster, store = build_trainer(
        tiny_config("train.max_steps=4"), run_dir=tmp_path / "run", progress=False
    )
    trainer.fit()
    seed = torch.from_numpy(store.gather([0], [0], 20))
    torch.testing.assert_close(Forecaster.load(tmp_path / "run").predict(seed, 4), forecaster.predict(seed, 4))
    torch.save({"weights": torch.zeros(1)}, tmp_path / "other.pt")
    with pytest.raises(InputError, match="not a posecast checkpoint"):
        Forecaster.load(tmp_path / "other.pt")
