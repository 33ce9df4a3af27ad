"""The built-in models and heads: importing this module imports every file that registers one.

:data:`posecast.models.registry.MODELS` and :data:`posecast.models.heads.registry.HEADS` import it on
their first read. ``models.manifest`` reads these imports and the files' ``@register_model`` lines with
``ast`` (no torch) for ``posecast list models`` and the help texts. A new built-in backbone is its file
plus one import here (``tests/models/test_manifest.py`` checks that no registering file is left out).
"""

from __future__ import annotations

from posecast.models import (
    constant_velocity,
    dlow,
    hisrep,
    humanmac,
    ltd,
    quaternet,
    rnn,
    seq2seq,
    simlpe,
    stars,
    zero_velocity,
)
from posecast.models.heads import dense, spl

__all__ = ["MODEL_MODULES", "HEAD_MODULES"]

#: the files that register the built-in models
MODEL_MODULES = (constant_velocity, dlow, hisrep, humanmac, ltd, quaternet, rnn, seq2seq, simlpe, stars, zero_velocity)
#: the files that register the built-in heads
HEAD_MODULES = (dense, spl)
