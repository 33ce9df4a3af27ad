"""Experiment configs: YAML presets and dotted overrides on one OmegaConf structured schema.

``load_config("h36m/rnn-spl", ["train.lr=5e-4"])`` starts from the defaults of
:class:`~posecast.training.config.ExperimentConfig`, merges the preset (after its ``base:`` chain)
and then the overrides; an unknown key or a value of the wrong type raises
:class:`~posecast.errors.InputError` naming the key. Presets live in ``posecast/configs/<dataset>/``.
"""

from __future__ import annotations

import functools
import os
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from posecast.errors import InputError, unknown_name

if TYPE_CHECKING:  # imported where used: listing presets needs no torch
    from posecast.training.config import ExperimentConfig

__all__ = ["load_config", "apply_overrides", "config_from_dict", "list_presets", "preset_path", "preset_value"]

_BASE_KEY = "base"  # a preset may start from another preset and change a few keys


def list_presets() -> list[str]:
    """Every preset name, ``<dataset>/<row>``, sorted."""
    root = resources.files("posecast.configs")
    names = []
    for group in root.iterdir():
        if group.is_dir() and not group.name.startswith(("_", ".")):
            names += [f"{group.name}/{f.name[:-5]}" for f in group.iterdir() if f.name.endswith(".yaml")]
    return sorted(names)


def preset_path(name: str) -> Path:
    """The YAML file of preset ``name`` (``"amass/rnn-spl"``)."""
    path = Path(str(resources.files("posecast.configs").joinpath(f"{name}.yaml")))
    if not path.is_file():
        presets = list_presets()
        raise unknown_name("preset", name, presets, listing=f"`posecast list presets` shows the {len(presets)} presets")
    return path


_MISSING = object()  # a key the preset does not set


def preset_value(preset: str, key: str, default=None):
    """One dotted ``key`` of a shipped preset as written: the preset's own value, else its ``base:``'s (not
    validated; plain YAML, no schema: `posecast list models` reads every preset's backbone in milliseconds)."""
    node = _plain_preset(preset)
    value = node
    for part in key.split("."):
        value = value.get(part, _MISSING) if isinstance(value, dict) else _MISSING
    if value is not _MISSING:
        return value
    base = node.get(_BASE_KEY)
    return preset_value(base, key, default) if isinstance(base, str) else default


@functools.cache
def _plain_preset(preset: str) -> dict:
    """A shipped preset's own keys, read once (libyaml's parser where it is installed: 20× faster)."""
    import yaml  # here: `posecast list` needs no YAML parser

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    node = yaml.load(preset_path(preset).read_text(), Loader=loader)  # noqa: S506 (a safe loader)
    return node if isinstance(node, dict) else {}


def load_config(
    preset: str | os.PathLike | None = None, overrides: list[str] | tuple[str, ...] = ()
) -> ExperimentConfig:
    """Compose defaults ← preset (a name or a YAML path) ← ``key=value`` overrides."""
    from posecast.training.config import ExperimentConfig  # here: it loads torch; `list presets` does not

    merged = OmegaConf.structured(ExperimentConfig)
    if preset is not None:
        merged = _merge(merged, _read_preset(preset), source=str(preset))
        if not merged.name:
            merged = _merge(merged, {"name": _preset_name(preset)}, source=str(preset))
    return _to_object(_merge_overrides(merged, overrides), source=str(preset) if preset else "config")


def apply_overrides(cfg: ExperimentConfig, overrides: list[str] | tuple[str, ...]) -> ExperimentConfig:
    """``cfg`` with ``key=value`` overrides applied (the same checks as :func:`load_config`)."""
    return _to_object(_merge_overrides(OmegaConf.structured(cfg), overrides), source="config")


def _merge_overrides(merged: DictConfig, overrides) -> DictConfig:
    from posecast.models.config import nested_keys  # here: with the schema, on the first override

    for item in overrides:
        if "=" not in item:
            raise InputError(f"override {item!r}: expected key=value, like train.lr=5e-4")
        key = item.split("=", 1)[0]
        moved = nested_keys(key.removeprefix("model.")) if key.startswith("model.") else []
        if moved:  # a key of the flat layout of earlier versions
            where = ", ".join(f"model.{k}" for k in moved)
            raise InputError(f"override {item!r}: unknown key {key!r}; model options live beside their model: {where}")
        try:
            update = OmegaConf.from_dotlist([item])
        except Exception as err:  # yaml.YAMLError: the value is read as YAML (a tag, an unclosed bracket)
            problem = str(err).splitlines()[0]
            raise InputError(f"override {item!r}: bad value for {key!r}: not a plain YAML value ({problem})") from None
        merged = _merge(merged, update, source=f"override {item!r}")
    return merged


def config_from_dict(data: dict) -> ExperimentConfig:
    """An :class:`ExperimentConfig` from its ``to_dict()`` form (as stored in a checkpoint); a model
    section in the flat layout of earlier versions is read through ``posecast.models.from_flat``."""
    from posecast.models.config import from_flat, is_flat
    from posecast.training.config import ExperimentConfig  # here: it loads torch; `list presets` does not

    model = data.get("model")
    if isinstance(model, dict) and is_flat(model):
        data = {**data, "model": from_flat(model)}
    return _to_object(
        _merge(OmegaConf.structured(ExperimentConfig), data, source="stored config"), source="stored config"
    )


def _preset_name(preset: str | os.PathLike) -> str:
    text = str(preset)
    return Path(text).stem if text.endswith((".yaml", ".yml")) else text


def _read_preset(preset: str | os.PathLike, seen: tuple[str, ...] = ()) -> DictConfig:
    """The preset's keys with its ``base:`` chain merged underneath (plain, not yet validated)."""
    text = str(preset)
    path = Path(text) if text.endswith((".yaml", ".yml")) else preset_path(text)
    if not path.is_file():
        raise InputError(f"{path}: no such config file")
    if str(path) in seen:
        raise InputError(f"{path}: preset base chain loops through {' -> '.join(seen)}")
    try:
        node = OmegaConf.load(path)
    except Exception as err:  # yaml.YAMLError and friends
        raise InputError(f"{path}: not a YAML config ({str(err).splitlines()[0]})") from err
    if not isinstance(node, DictConfig):
        raise InputError(f"{path}: a config must be a YAML mapping")
    if not node:  # OmegaConf reads an empty file (or one of comments, or `{}`) as no keys: the defaults, silently
        raise InputError(f"{path}: the config file is empty (no keys); give a preset's keys, or `base: PRESET`")
    base = node.pop(_BASE_KEY, None)
    if base is None:
        return node
    if not isinstance(base, str):
        raise InputError(f"{path}: bad value for 'base': a preset name or YAML file, got {base!r}")
    return OmegaConf.merge(_read_preset(base, seen + (str(path),)), node)


def _merge(schema: DictConfig, update, *, source: str) -> DictConfig:
    _check_sections(schema, update, source=source)
    try:
        return OmegaConf.merge(schema, update)
    except OmegaConfBaseException as err:
        raise InputError(f"{source}: {_describe(err)}") from None


def _to_object(merged: DictConfig, *, source: str) -> ExperimentConfig:
    try:
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as err:
        raise InputError(f"{source}: {_describe(err)}") from None
    except InputError as err:  # a dataclass __post_init__ rejected a value
        raise InputError(f"{source}: {err}") from None


def _check_sections(schema: DictConfig, update, *, source: str, prefix: str = "") -> None:
    """A section (``model``, ``train``, ...) given a plain value: OmegaConf's merge error names no key."""
    if not isinstance(update, (dict, DictConfig)):
        return
    for key in update:
        node = schema.get(key) if isinstance(schema, DictConfig) and key in schema else None
        if isinstance(node, DictConfig):
            value = update[key]
            if not isinstance(value, (dict, DictConfig)):
                raise InputError(
                    f"{source}: bad value for {prefix + str(key)!r}: a section of fields (key: value lines), "
                    f"got {value!r}"
                )
            _check_sections(node, value, source=source, prefix=f"{prefix}{key}.")


def _describe(err: OmegaConfBaseException) -> str:
    key = getattr(err, "full_key", None) or "?"
    message = str(err).splitlines()[0]
    kind = "unknown key" if type(err).__name__ == "ConfigKeyError" else "bad value for"
    return f"{kind} {key!r}: {message}"
