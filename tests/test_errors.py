"""``posecast.errors``: every registry's unknown name suggests the closest registered one."""

from __future__ import annotations

import pytest

from posecast.config import list_presets, preset_path
from posecast.data.datasets import get_dataset, list_datasets
from posecast.errors import InputError, did_you_mean, unknown_name
from posecast.evaluation.protocols import get_protocol, list_protocols
from posecast.models import list_baselines, list_heads, list_models
from posecast.models.heads.registry import head_entry
from posecast.models.registry import baseline_model, model_entry
from posecast.skeleton import SKELETON_NAMES, get_skeleton

#: registry → (its getter, its names)
REGISTRIES = {
    "preset": (preset_path, list_presets),
    "protocol": (get_protocol, list_protocols),
    "dataset": (get_dataset, list_datasets),
    "skeleton": (get_skeleton, lambda: list(SKELETON_NAMES)),
    "model": (model_entry, list_models),
    "head": (head_entry, list_heads),
    "baseline": (baseline_model, list_baselines),
}


def test_did_you_mean_names_the_closest_and_nothing_when_none_is_close():
    assert did_you_mean("amass-spll", ["h36m-srnn", "amass-spl", "bvh-spl"]) == " (did you mean 'amass-spl'?)"
    assert did_you_mean("zzzz", ["amass-spl", "bvh-spl"]) == ""
    err = unknown_name("thing", "rnx", ["rnn", "seq2seq"])
    assert str(err) == "unknown thing 'rnx' (did you mean 'rnn'?); expected one of rnn, seq2seq"


@pytest.mark.parametrize("kind", REGISTRIES)
def test_each_registry_suggests_a_name_one_letter_off(kind):
    get, names = REGISTRIES[kind]
    for name in names():
        get(name)  # every listed name is found
    name = names()[0]
    with pytest.raises(InputError) as err:
        get(name + "x")
    line = str(err.value)
    assert line.startswith(f"unknown {kind} {name + 'x'!r} (did you mean "), line
    assert "\n" not in line
    with pytest.raises(InputError, match=r"unknown .*'qqqqqqqqqqqq'; "):
        get("qqqqqqqqqqqq")
