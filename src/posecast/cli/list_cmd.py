"""``posecast list presets|models``: the shipped experiment presets, the registered models."""

from __future__ import annotations

import argparse

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("list", help="list the experiment presets or the registered models")
    p.add_argument("what", choices=("presets", "models"))
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    print(_presets() if args.what == "presets" else _models(), end="")
    return 0


def _presets() -> str:
    from posecast.config import list_presets, preset_path

    names = list_presets()
    width = max(map(len, names))
    return "".join(f"{name:<{width}}  {_first_comment(preset_path(name))}\n" for name in names)


def _first_comment(path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def _models() -> str:
    """Each registered backbone with the parameter counts of its AMASS presets (SMPL, 15 joints).

    "TF count" leaves out the second bias torch's LSTM/GRU cells carry: the authors' TensorFlow
    cells have one, so that column is the number SPEC §6 gives (RNN-SPL 6,295,303).
    """
    import torch

    from posecast.config import list_presets, load_config
    from posecast.models import build_model, list_models, parameter_count

    rows = []
    for backbone in list_models():
        presets = [p for p in list_presets() if p.startswith("amass/") and load_config(p).model.backbone == backbone]
        if not presets:
            rows.append((backbone, "-", "-", "-"))
        for name in presets:
            cfg = load_config(name)
            with torch.device("meta"):  # shapes only: counting needs no memory and no initialisation
                model = build_model(cfg.model, skeleton="smpl", rep=cfg.data.representation)
            rows.append((backbone, name, f"{parameter_count(model):,}", f"{parameter_count(model, one_rnn_bias=True):,}"))
    header = ("model", "AMASS preset", "parameters", "TF count (one RNN bias)")
    widths = [max(len(r[i]) for r in rows + [header]) for i in range(len(header))]
    lines = [f"{a:<{widths[0]}}  {b:<{widths[1]}}  {c:>{widths[2]}}  {d:>{widths[3]}}" for a, b, c, d in [header, *rows]]
    return "\n".join(lines) + "\n"
