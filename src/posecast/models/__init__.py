"""Motion models: one interface (``MotionModel``), a registry of backbones, a registry of output heads.

Importing this package registers every backbone (``zero_velocity``, ``constant_velocity``, ``rnn``,
``seq2seq``, ``quaternet``, ``simlpe``, ``ltd``, ``hisrep``) and head (``dense``, ``linear``, ``spl``); each keeps its
options dataclass beside it, composed under ``model.<name>`` by :func:`model_config_class`.
"""

from posecast.models import (  # noqa: F401  (registers the backbones)
    constant_velocity,
    hisrep,
    ltd,
    quaternet,
    rnn,
    seq2seq,
    simlpe,
    zero_velocity,
)
from posecast.models.base import Cell, ModelOutput, MotionModel, check_finite_weights, parameter_count
from posecast.models.config import ModelConfig, from_flat, model_config, model_config_class
from posecast.models.constant_velocity import ConstantVelocity
from posecast.models.gcn import GCN
from posecast.models.heads import (
    DenseHead,
    HeadSpec,
    LinearHead,
    SPLHead,
    build_head,
    list_heads,
    register_head,
    spl_inputs,
    unregister_head,
)
from posecast.models.hisrep import HisRep, HisRepConfig
from posecast.models.ltd import LTD, LTDConfig
from posecast.models.quaternet import QuaterNet, QuaterNetConfig
from posecast.models.registry import (
    baseline_model,
    build_model,
    list_baselines,
    list_models,
    model_entry,
    register_model,
    unregister_model,
)
from posecast.models.rnn import RNN, RNNConfig
from posecast.models.seq2seq import Seq2seq, Seq2seqConfig
from posecast.models.simlpe import SiMLPe, SiMLPeConfig
from posecast.models.zero_velocity import ZeroVelocity

__all__ = [
    "MotionModel",
    "ModelOutput",
    "ModelConfig",
    "Cell",
    "model_config",
    "model_config_class",
    "from_flat",
    "build_model",
    "list_models",
    "list_baselines",
    "baseline_model",
    "model_entry",
    "parameter_count",
    "check_finite_weights",
    "register_model",
    "unregister_model",
    "build_head",
    "list_heads",
    "register_head",
    "unregister_head",
    "HeadSpec",
    "DenseHead",
    "LinearHead",
    "SPLHead",
    "spl_inputs",
    "ZeroVelocity",
    "ConstantVelocity",
    "RNN",
    "RNNConfig",
    "Seq2seq",
    "Seq2seqConfig",
    "QuaterNet",
    "QuaterNetConfig",
    "SiMLPe",
    "SiMLPeConfig",
    "GCN",
    "LTD",
    "LTDConfig",
    "HisRep",
    "HisRepConfig",
]
