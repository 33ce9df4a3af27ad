"""Motion models: one interface (``MotionModel``), a registry of backbones, and their output heads.

Importing this package registers every backbone: ``zero_velocity``, ``constant_velocity``, ``rnn``, ``seq2seq``,
``quaternet``, ``simlpe``.
"""

from posecast.models import constant_velocity, quaternet, rnn, seq2seq, simlpe, zero_velocity  # noqa: F401  (registers the backbones)
from posecast.models.base import ModelOutput, MotionModel, parameter_count
from posecast.models.config import ModelConfig
from posecast.models.constant_velocity import ConstantVelocity
from posecast.models.heads import DenseHead, LinearHead, SPLHead, build_head, spl_inputs
from posecast.models.quaternet import QuaterNet
from posecast.models.registry import build_model, list_models, register_model
from posecast.models.rnn import RNN
from posecast.models.seq2seq import Seq2seq
from posecast.models.simlpe import SiMLPe
from posecast.models.zero_velocity import ZeroVelocity

__all__ = [
    "MotionModel",
    "ModelOutput",
    "ModelConfig",
    "build_model",
    "list_models",
    "parameter_count",
    "register_model",
    "build_head",
    "DenseHead",
    "LinearHead",
    "SPLHead",
    "spl_inputs",
    "ZeroVelocity",
    "ConstantVelocity",
    "RNN",
    "Seq2seq",
    "QuaterNet",
    "SiMLPe",
]
