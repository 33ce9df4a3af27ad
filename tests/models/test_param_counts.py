"""Parameter counts of the authors' AMASS models (docs/models/spl.md#parameter-counts), allowing for torch RNNs'
second bias."""

from __future__ import annotations

import pytest
import torch

from posecast.config import load_config
from posecast.models import build_model, parameter_count

# preset → the count the SPL authors give (TensorFlow cells: one bias vector)
AUTHORS = {
    "amass/rnn-spl": 6_295_303,
    "amass/rnn": 6_395_527,
    "amass/seq2seq-spl": 5_376_557,
    "amass/seq2seq": 4_428_845,
}


@pytest.mark.parametrize(("preset", "expected"), AUTHORS.items())
def test_parameter_count_matches_the_authors(preset, expected):
    cfg = load_config(preset)
    with torch.device("meta"):  # the architecture only, no memory
        model = build_model(cfg.model, skeleton="smpl", rep=cfg.data.representation)
    got = parameter_count(model, one_rnn_bias=True)
    assert got == expected, f"{preset}: {got:,} != {expected:,}"
    # torch's LSTM has two bias vectors (b_ih and b_hh): 4·1024 more
    assert parameter_count(model) == expected + 4 * cfg.model.options.hidden


def test_one_rnn_bias_drops_the_second_bias_of_every_layer():
    gru = torch.nn.GRU(3, 5, num_layers=2)
    assert parameter_count(gru) - parameter_count(gru, one_rnn_bias=True) == 2 * 3 * 5
