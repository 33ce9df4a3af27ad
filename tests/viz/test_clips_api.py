"""The checkpoint → clip path below the CLI: ``posecast.api.load_clip`` / ``render_clip`` / ``export_clip``."""

from __future__ import annotations

import pytest
import torch

from posecast import api
from posecast.errors import InputError
from posecast.evaluation.clips import bvh_path, render_path


@pytest.fixture(scope="module")
def zero_velocity_clip(view_inputs):
    checkpoint = view_inputs["checkpoints"][0]  # zero-velocity
    return api.load_clip(checkpoint=checkpoint, protocol="amass-spl", data=view_inputs["store"].path, sample=1)


def test_a_checkpoint_clip_holds_the_prediction_after_its_seed(zero_velocity_clip):
    clip = zero_velocity_clip
    assert set(clip.tracks) == {"prediction", "ground truth"} and clip.fps == 60
    assert clip.tracks["prediction"].shape == clip.tracks["ground truth"].shape
    # zero-velocity: every predicted frame is the last seed frame
    torch.testing.assert_close(clip.tracks["prediction"], clip.seed[-1:].expand_as(clip.tracks["prediction"]))


def test_export_then_load_gives_the_same_rotations(zero_velocity_clip, tmp_path):
    clip = zero_velocity_clip
    path, frames = api.export_clip(clip, tmp_path / "p.bvh")
    assert frames == clip.seed.shape[0] + clip.tracks["prediction"].shape[0]
    back = api.load_clip(path)
    (sequence,) = back.tracks.values()
    expected = torch.cat([clip.seed, clip.tracks["prediction"]])
    torch.testing.assert_close(sequence, expected, atol=1e-4, rtol=0)  # BVH stores degrees as text
    truth, n = api.export_clip(clip, tmp_path / "t.bvh", track="target", with_seed=False)
    torch.testing.assert_close(
        next(iter(api.load_clip(truth).tracks.values())), clip.tracks["ground truth"], atol=1e-4, rtol=0
    )
    assert n == clip.tracks["ground truth"].shape[0]


def test_render_clip_writes_the_file_its_suffix_names(zero_velocity_clip, tmp_path):
    out = api.render_clip(zero_velocity_clip, tmp_path / "strip.png", every=30)
    assert out.is_file() and out.stat().st_size > 0


@pytest.mark.parametrize(("check", "name"), [(render_path, "x.bvh"), (bvh_path, "x.png")])
def test_outputs_of_another_kind_are_refused(check, name, tmp_path):
    with pytest.raises(InputError, match=f"{name}: "):
        check(tmp_path / name)


def test_a_clip_needs_an_input_or_a_checkpoint():
    with pytest.raises(InputError, match="give an INPUT file, or --checkpoint"):
        api.load_clip()
