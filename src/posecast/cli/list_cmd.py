"""``posecast list presets|models|protocols|datasets``: the shipped presets, the registered models, protocols and
datasets."""

from __future__ import annotations

import argparse

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "list",
        help="list the experiment presets or the registered models",
        description="presets: every shipped preset (one per row of Tables 5-7; `posecast train PRESET`) with its "
        "description. models: every registered backbone with the parameter counts of its AMASS presets; "
        '"TF count (one RNN bias)" leaves out the second bias vector that torch\'s LSTM/GRU cells carry and '
        "the authors' TensorFlow cells do not, so it is the number the paper gives.",
    )
    p.add_argument(
        "what",
        nargs="?",
        choices=("presets", "models", "protocols", "datasets"),
        help="what to list (without it: what can be listed)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.what is None:
        print(
            "posecast list presets     the shipped experiment presets\n"
            "posecast list models      the registered models with parameter counts\n"
            "posecast list protocols   the evaluation protocols\n"
            "posecast list datasets    the registered datasets: skeleton, frame rates, file layouts"
        )
        return 0
    listing = {"presets": _presets, "models": _models, "protocols": _protocols, "datasets": _datasets}
    print(listing[args.what](), end="")
    return 0


def _presets() -> str:
    from posecast.config import list_presets, preset_path

    names = list_presets()
    width = max(map(len, names))
    return "".join(f"{name:<{width}}  {_first_comment(preset_path(name))}\n" for name in names)


def _protocols() -> str:
    from posecast.evaluation.protocols import PROTOCOLS

    rows = [
        (p.name, p.skeleton or "store's", f"{p.fps:g}", f"{p.seed_frames} + {p.target_frames}", p.metric, p.description)
        for p in PROTOCOLS.values()
    ]
    return _table(("protocol", "skeleton", "fps", "frames", "metric", ""), rows)


def _datasets() -> str:
    from posecast.data.datasets import get_dataset, list_datasets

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
    """Each registered backbone with the parameter counts of its AMASS presets (SMPL, 15 joints), or
    of its presets on other datasets where it has no AMASS one (siMLPe: H3.6M's 22 position joints).

    "TF count" leaves out the second bias torch's LSTM/GRU cells carry: the authors' TensorFlow
    cells have one, so that column is the number SPEC §6 gives (RNN-SPL 6,295,303).
    """
    import torch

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
