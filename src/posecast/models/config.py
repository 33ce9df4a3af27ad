"""The model section of an experiment config, composed from the registries.

``model: {backbone: rnn, head: spl, rnn: {cell: gru, hidden: 1024}, spl: {variant: dense}}``: the two
choices name a registered backbone and head; every registered model and head with an options
dataclass adds its section ``model.<name>`` (its defaults), so an override such as
``model.rnn.hidden=512`` is type-checked by OmegaConf and a section of an unselected model is
harmless. The schema class is built from the registries when asked (``model_config_class``), so a
model registered at any time has its section.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import ClassVar

from posecast.errors import InputError
from posecast.models.heads.registry import head_entry, list_heads
from posecast.models.options import Options, choices
from posecast.models.registry import list_models, model_entry

__all__ = ["ModelConfig", "model_config", "model_config_class", "from_flat", "is_flat", "nested_keys"]

_DEFAULT_BACKBONE, _DEFAULT_HEAD = "rnn", "spl"  # RNN-SPL on AMASS (the SPL paper's appendix Table 4)


@dataclasses.dataclass(frozen=True)
class ModelConfig(Options):
    """The base of the schema: ``backbone`` and ``head`` name registered entries; ``model_config_class()``
    adds one field per options section. Build instances with :func:`model_config`."""

    section: ClassVar[str] = "model"
    backbone: str = _DEFAULT_BACKBONE  # the schema's Backbone/Head enums: a bad name lists the registered ones
    head: str = _DEFAULT_HEAD

    @property
    def options(self):
        """The selected backbone's options (None for a model without any)."""
        return getattr(self, str(self.backbone), None)

    @property
    def head_options(self):
        """The selected head's options (None for a head without any)."""
        return getattr(self, str(self.head), None)

    def to_dict(self) -> dict:
        """The nested plain form a checkpoint stores (``model_config`` reads it back)."""
        return dataclasses.asdict(self)

    def __reduce__(self):
        # The schema class is made at run time: pickle (DDP's spawned workers) rebuilds it from the registries.
        return (model_config, (self.to_dict(),))


_SCHEMAS: dict[tuple, type[ModelConfig]] = {}


def model_config_class() -> type[ModelConfig]:
    """The ``ModelConfig`` schema of the models and heads registered now (one class per registry state)."""
    sections = [(name, model_entry(name).options) for name in list_models()]
    sections += [(name, head_entry(name).options) for name in list_heads()]
    sections = [(name, options) for name, options in sections if options is not None]
    shared = sorted(set(list_models()) & set(list_heads()))
    if shared:  # the registries refuse it where they can; a head registered after a model of its name lands here
        raise ValueError(f"{', '.join(shared)}: a model's and a head's name; each names a section model.<name>")
    key = (tuple(list_models()), tuple(list_heads()), tuple(sections))
    if key not in _SCHEMAS:
        backbone = choices("Backbone", list_models())
        head = choices("Head", list_heads())
        default_backbone = _DEFAULT_BACKBONE if _DEFAULT_BACKBONE in list_models() else list_models()[0]
        default_head = _DEFAULT_HEAD if _DEFAULT_HEAD in list_heads() else list_heads()[0]
        fields = [
            ("backbone", backbone, dataclasses.field(default=backbone(default_backbone))),
            ("head", head, dataclasses.field(default=head(default_head))),
            *[(name, options, dataclasses.field(default_factory=options)) for name, options in sections],
        ]
        _SCHEMAS[key] = dataclasses.make_dataclass(
            "ModelConfig", fields, bases=(ModelConfig,), frozen=True, namespace={"__module__": __name__}
        )
    return _SCHEMAS[key]


def model_config(cfg: Mapping | None = None, /, **values) -> ModelConfig:
    """A validated model config from its nested form (a mapping, or keywords), e.g.
    ``model_config(backbone="rnn", head="dense", rnn={"hidden": 16}, dense={"hidden": 8})``.
    The flat form of earlier versions (``hidden``, ``spl_variant``, ...) is read through :func:`from_flat`.
    """
    values = {**(dict(cfg) if cfg is not None else {}), **values}
    if is_flat(values):
        values = from_flat(values)
    schema = model_config_class()
    known = {f.name: f for f in dataclasses.fields(schema)}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise InputError(f"model config: unknown keys {unknown}")
    built = {}
    for name, value in values.items():
        section = known[name].type
        if isinstance(section, type) and dataclasses.is_dataclass(section) and not isinstance(value, section):
            if not isinstance(value, Mapping):
                raise InputError(f"model.{name}: a section of fields (key: value), got {value!r}")
            try:
                value = section(**dict(value))
            except TypeError as err:
                raise InputError(f"model.{name}: {err}") from None
        built[name] = value
    return schema(**built)


# The flat layout of earlier versions (checkpoints, run configs): each section, the prefix its keys
# carried there, and its keys (``spl_hidden`` → ``spl.hidden``). Only the selected backbone's and
# head's sections are filled: the others keep their defaults, as a new run of that model would.
_FLAT_SECTIONS = {
    "rnn": ("", ("cell", "hidden", "num_layers", "embed", "input_dropout")),
    "seq2seq": ("seq2seq_", ("cell", "hidden", "num_layers", "input_dropout", "seq2seq_variant")),
    "quaternet": (
        "",
        ("cell", "hidden", "num_layers", "teacher_forcing_ratio", "teacher_forcing_decay", "norm_penalty"),
    ),
    "simlpe": ("simlpe_", ("simlpe_frames", "simlpe_blocks", "simlpe_out", "simlpe_head_on")),
    "dense": ("head_", ("head_hidden",)),
    "spl": ("spl_", ("spl_variant", "spl_tree", "spl_tree_seed", "spl_hidden")),
}
_FLAT_KEYS = {key for _, keys in _FLAT_SECTIONS.values() for key in keys}


def from_flat(flat: Mapping) -> dict:
    """The nested form of a flat model config of earlier versions (``{"backbone", "cell", "hidden",
    "spl_variant", ...}``): the old keys of the selected backbone and head land in their sections."""
    nested: dict = {key: flat[key] for key in ("backbone", "head") if key in flat}
    unknown = sorted(set(flat) - _FLAT_KEYS - {"backbone", "head"})
    if unknown:
        raise InputError(f"model config: unknown keys {unknown}")
    selected = (flat.get("backbone", _DEFAULT_BACKBONE), flat.get("head", _DEFAULT_HEAD))
    for section, (prefix, keys) in _FLAT_SECTIONS.items():
        values = {key.removeprefix(prefix): flat[key] for key in keys if key in flat and section in selected}
        if values:
            nested[section] = values
    return nested


def nested_keys(flat_key: str) -> list[str]:
    """Where a key of the flat layout lives now (``hidden`` → ``rnn.hidden``, ``seq2seq.hidden``, ...)."""
    return [
        f"{section}.{flat_key.removeprefix(prefix)}"
        for section, (prefix, keys) in _FLAT_SECTIONS.items()
        if flat_key in keys
    ]


def is_flat(values: Mapping) -> bool:
    """Whether a model config is in the flat layout of earlier versions."""
    return any(key in _FLAT_KEYS for key in values)
