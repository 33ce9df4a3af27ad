"""``posecast list presets|models|protocols|datasets``: the shipped presets, the registered models, protocols and
datasets."""

from __future__ import annotations

import argparse
from collections import Counter

from posecast.errors import InputError

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "list",
        help="list the experiment presets or the registered models",
        description="presets: every shipped preset (one per row of Tables 5-7; `posecast train PRESET`) with its "
        "description. models: every built-in backbone, whether it is learned or a baseline, its representations "
        "and its presets; with --parameters the parameter counts of its AMASS presets instead, where "
        '"TF count (one RNN bias)" leaves out the second bias vector that torch\'s LSTM/GRU cells carry and '
        "the authors' TensorFlow cells do not, so it is the number the paper gives.",
    )
    p.add_argument(
        "what",
        nargs="?",
        choices=("presets", "models", "protocols", "datasets"),
        help="what to list (without it: what can be listed)",
    )
    p.add_argument(
        "--parameters",
        action="store_true",
        help="with models: count each model's parameters on its presets (imports torch and builds every "
        "model: takes seconds)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.what is None:
        print(
            "posecast list presets     the shipped experiment presets\n"
            "posecast list models      the built-in models: kind, representations, presets "
            "(--parameters: parameter counts)\n"
            "posecast list protocols   the evaluation protocols\n"
            "posecast list datasets    the registered datasets: skeleton, frame rates, file layouts"
        )
        return 0
    if args.parameters and args.what != "models":
        raise InputError(
            f"--parameters counts the parameters of models, not of {args.what}: posecast list models --parameters"
        )
    models = _parameters if args.parameters else _models
    listing = {"presets": _presets, "models": models, "protocols": _protocols, "datasets": _datasets}
    print(listing[args.what](), end="")
    return 0


def _presets() -> str:
    from posecast.config import list_presets, preset_path  # here: each listing loads only what it lists

    names = list_presets()
    width = max(map(len, names))
    return "".join(f"{name:<{width}}  {_first_comment(preset_path(name))}\n" for name in names)


def _protocols() -> str:
    from posecast.evaluation.protocols import PROTOCOLS  # here: each listing loads only what it lists

    rows = [
        (p.name, p.skeleton or "store's", f"{p.fps:g}", f"{p.seed_frames} + {p.target_frames}", p.metric, p.description)
        for p in PROTOCOLS.values()
    ]
    return _table(("protocol", "skeleton", "fps", "frames", "metric", ""), rows)


def _datasets() -> str:
    from posecast.data.datasets import get_dataset, list_datasets  # here: each listing loads only what it lists

    entries = [get_dataset(name) for name in list_datasets()]
    rows = [
        (
            d.name,
            d.skeleton or "the files'",
            d.rate(),
            d.describe_layouts()
            if d.layouts
            else (f"{', '.join(d.suffixes)} (prepare only)" if d.suffixes else "generated"),
            ", ".join(f"{k} = {v}" for k, v in d.split_aliases.items()) or "-",
            d.description,
        )
        for d in entries
    ]
    return _table(("dataset", "skeleton", "fps", "files", "split aliases", ""), rows)


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    """Columns padded to their widest cell; the last column (a description) is not padded."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header) - 1)]
    return "".join("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1] + "\n" for r in [header, *rows])


def _first_comment(path) -> str:
    """The preset's leading comment block as one line (whole sentences, never cut)."""
    block = []
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            block.append(line.lstrip("# ").strip())
        elif block or line.strip():
            break
    return " ".join(part for part in block if part)


def _models() -> str:
    """Each backbone: learned or a baseline, its representations and its presets by dataset folder, read
    from the model files and the presets without importing torch (``models.manifest.known_models``)."""
    from posecast.config import list_presets, preset_value  # here: each listing loads only what it lists
    from posecast.models.manifest import known_models

    backbones = {name: preset_value(name, "model.backbone") for name in list_presets()}
    rows = []
    for info in known_models().values():
        folders = Counter(name.split("/")[0] for name, backbone in backbones.items() if backbone == info.name)
        rows.append(
            (
                info.name,
                "baseline" if info.baseline else "learned",
                ", ".join(info.representations or ("see the model",)),
                ", ".join(f"{folder} {count}" for folder, count in sorted(folders.items())) or "-",
            )
        )
    note = "`posecast list presets` names the presets; `posecast list models --parameters` counts the parameters."
    return _table(("model", "kind", "representations", "presets"), rows) + "\n" + note + "\n"


def _parameters() -> str:
    """Each registered backbone with the parameter counts of its AMASS presets (SMPL, 15 joints), or
    of its presets on other datasets where it has no AMASS one (siMLPe: H3.6M's 22 position joints).

    "TF count" leaves out the second bias torch's LSTM/GRU cells carry: the authors' TensorFlow
    cells have one, so that column is the number the SPL authors give (RNN-SPL
    6,295,303; docs/models/spl.md#parameter-counts).
    """
    import torch  # here: only --parameters builds models

    from posecast.config import list_presets, load_config
    from posecast.models import build_model, list_models, parameter_count

    rows = []
    configs = {name: load_config(name) for name in list_presets()}  # each preset read once
    for backbone in list_models():
        own = [p for p, cfg in configs.items() if cfg.model.backbone == backbone]
        presets = [p for p in own if p.startswith("amass/")] or own
        if not presets:
            rows.append((backbone, "-", "-", "-"))
        for name in presets:
            cfg = configs[name]
            skeleton = cfg.data.dataset if cfg.data.dataset in ("h36m", "cmu") else "smpl"
            with torch.device("meta"):  # shapes only: counting needs no memory and no initialisation
                model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation)
            rows.append(
                (backbone, name, f"{parameter_count(model):,}", f"{parameter_count(model, one_rnn_bias=True):,}")
            )
    header = ("model", "preset (AMASS where there is one)", "parameters", "TF count (one RNN bias)")
    widths = [max(len(r[i]) for r in rows + [header]) for i in range(len(header))]
    lines = [
        f"{a:<{widths[0]}}  {b:<{widths[1]}}  {c:>{widths[2]}}  {d:>{widths[3]}}" for a, b, c, d in [header, *rows]
    ]
    note = (
        "TF count: without the second bias vector of torch's LSTM/GRU cells (the authors' TensorFlow cells have one), "
        "the count the paper reports."
    )
    return "\n".join(lines) + "\n\n" + note + "\n"
