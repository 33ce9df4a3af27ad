"""Parameter counts of the authors' AMASS models (SPEC §6), allowing for torch RNNs' second bias."""

from __future__ import annotations

import pytest
import torch

from posecast.models import ModelConfig, build_model

AUTHORS = [
    ("RNN-SPL", dict(backbone="rnn", head="spl", spl_variant="dense", spl_hidden=64), "rotmat", 6_295_303),
    ("RNN", dict(backbone="rnn", head="dense"), "rotmat", 6_395_527),
    ("Seq2seq-SPL", dict(backbone="seq2seq", head="spl", spl_variant="dense", spl_hidden=64), "expmap", 5_376_557),
    ("Seq2seq", dict(backbone="seq2seq", head="linear"), "expmap", 4_428_845),
]


@pytest.mark.parametrize(("label", "fields", "rep", "expected"), AUTHORS, ids=[a[0] for a in AUTHORS])
def test_parameter_count_matches_the_authors(label, fields, rep, expected):
    model = build_model(ModelConfig(cell="lstm", hidden=1024, **fields), skeleton="smpl", rep=rep)
    total = sum(p.numel() for p in model.parameters())
    # TF's LSTM has one bias vector, torch's two (b_ih and b_hh): drop the second.
    second_bias = sum(
        p.numel() for m in model.modules() if isinstance(m, torch.nn.RNNBase) for n, p in m.named_parameters() if "bias_hh" in n
    )
    assert total - second_bias == expected, f"{label}: {total - second_bias:,} != {expected:,}"
