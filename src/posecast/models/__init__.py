"""Motion models: one interface (``MotionModel``), a registry of backbones, a registry of output heads.

The first read of a registry (``list_models``, ``build_model``, ...) imports the built-in backbones
(``zero_velocity``, ``constant_velocity``, ``rnn``, ``seq2seq``, ``quaternet``, ``simlpe``, ``ltd``, ``hisrep``, the
generative ``dlow`` and ``humanmac``, the imported ``stars``) and heads (``dense``, ``linear``, ``spl``) that
``models.catalog`` lists; each keeps its options dataclass beside it, composed under ``model.<name>`` by
:func:`model_config_class`. Names load on first use (``posecast.lazy``).
"""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.models.base": (
            "Cell",
            "ModelOutput",
            "MotionModel",
            "check_finite_weights",
            "parameter_count",
        ),
        "posecast.models.config": (
            "ModelConfig",
            "from_flat",
            "model_config",
            "model_config_class",
        ),
        "posecast.models.constant_velocity": ("ConstantVelocity",),
        "posecast.models.dlow": (
            "DLow",
            "DLowConfig",
        ),
        "posecast.models.gcn": ("GCN",),
        "posecast.models.heads": (
            "DenseHead",
            "HeadSpec",
            "LinearHead",
            "SPLHead",
            "build_head",
            "list_heads",
            "register_head",
            "spl_inputs",
            "unregister_head",
        ),
        "posecast.models.hisrep": (
            "HisRep",
            "HisRepConfig",
        ),
        "posecast.models.humanmac": (
            "HumanMAC",
            "HumanMACConfig",
        ),
        "posecast.models.ltd": (
            "LTD",
            "LTDConfig",
        ),
        "posecast.models.quaternet": (
            "QuaterNet",
            "QuaterNetConfig",
        ),
        "posecast.models.factory": ("build_model",),
        "posecast.models.registry": (
            "Importer",
            "ModelEntry",
            "baseline_model",
            "list_baselines",
            "list_models",
            "model_entry",
            "register_model",
            "unregister_model",
        ),
        "posecast.models.rnn": (
            "RNN",
            "RNNConfig",
        ),
        "posecast.models.seq2seq": (
            "Seq2seq",
            "Seq2seqConfig",
        ),
        "posecast.models.simlpe": (
            "SiMLPe",
            "SiMLPeConfig",
        ),
        "posecast.models.zero_velocity": ("ZeroVelocity",),
    },
)
