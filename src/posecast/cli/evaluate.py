"""``posecast evaluate``: score a trained checkpoint with a protocol, as ``posecast score`` reports it."""

from __future__ import annotations

import argparse
from pathlib import Path

from posecast.cli._output import add_protocol_options, add_sampling_options, sampling_options, show_result
from posecast.evaluation.protocols import get_protocol
from posecast.fileio import check_writable, write_json
from posecast.runs import RunFolder

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="score a trained checkpoint (or run folder) with a protocol",
        description="Load a checkpoint (or a run folder's best.pt), predict the protocol's test windows of --data "
        "from their seeds, and print the protocol's table; --json writes the `posecast score --json` shape. "
        "For a run folder (or a checkpoint in one) the result also goes to RUN/eval/<protocol>.json, which "
        "`posecast report` reads (other protocols' results stay); not with a --target-frames (or --samples) of its "
        "own. A stochastic protocol (humaneva-dlow, h36m-dlow) draws K futures a window, all K in one pass a batch.",
    )
    p.add_argument("checkpoint", metavar="CKPT", help="a checkpoint file, or a run folder (its best.pt)")
    add_protocol_options(p, data_help="a prepared store, or a raw H3.6M (S1 … S11) or CMU (train/, test/) folder")
    add_sampling_options(p)
    p.set_defaults(func=run)


def _run_result_file(args: argparse.Namespace) -> Path | None:
    """``RUN/eval/<protocol>.json`` of the run the checkpoint belongs to; None for a loose checkpoint or for
    other target frames (or another K) than the protocol's (not the protocol's result)."""
    protocol = get_protocol(args.protocol)
    if args.target_frames not in (None, protocol.target_frames):
        return None
    if args.samples is not None and (protocol.stochastic is None or args.samples != protocol.stochastic.samples):
        return None
    path = Path(args.checkpoint)
    run = RunFolder(path) if path.is_dir() else RunFolder.of_checkpoint(path)
    return None if run is None else check_writable(run.eval(protocol.name), what="run result")  # before the work


def run(args: argparse.Namespace) -> int:
    from posecast.evaluation.report import save_run_result  # here: --help loads no torch
    from posecast.evaluation.runner import evaluate_forecaster
    from posecast.forecaster import Forecaster

    forecaster = Forecaster.load(args.checkpoint)
    run_file = _run_result_file(args)
    result = evaluate_forecaster(
        forecaster, args.data, args.protocol, target_frames=args.target_frames, **sampling_options(args)
    )
    preset = forecaster.meta.get("preset", "")
    shown = {**result, "checkpoint": str(args.checkpoint), "preset": preset}
    if args.json:  # the files first: one that cannot be written fails the command before it reports success
        write_json(args.json, shown)
    if run_file is not None:
        save_run_result(run_file.parent.parent, result, preset=preset, seed=forecaster.meta.get("seed"))
    code = show_result(shown, json_path=None)
    if run_file is not None:
        print(f"wrote {run_file}")
    return code
