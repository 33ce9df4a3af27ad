"""``posecast prepare DATASET --raw DIR --out DIR``: build a training store from a raw dataset folder."""

from __future__ import annotations

import argparse
import textwrap

from posecast.cli._args import options, positive_float

__all__ = ["register"]

_WIDTH = 100  # the epilog's and description's line width (argparse does not wrap a raw epilog)


def _takers(option: str) -> str:
    """``AMASS, BVH``: the registered datasets that take a ``prepare`` option (``Dataset.options``)."""
    from posecast.data.datasets import get_dataset, list_datasets  # here: `posecast --help` reads no dataset

    return ", ".join(name.upper() for name in list_datasets() if option in get_dataset(name).options)


def _datasets_epilog(names: list[str]) -> str:
    """``which benchmark each DATASET prepares:`` and one indented paragraph a dataset (its description)."""
    from posecast.data.datasets import get_dataset  # here: `posecast --help` reads no dataset

    width = max(map(len, names)) + 4
    paragraphs = [
        textwrap.fill(
            get_dataset(name).description,
            width=_WIDTH,
            initial_indent=f"  {name}".ljust(width),
            subsequent_indent=" " * width,
            break_on_hyphens=False,
        )
        for name in names
    ]
    return "\n".join(["which data and benchmark each DATASET prepares:", *paragraphs])


def register(subparsers) -> None:
    from posecast.data.datasets import get_dataset, list_datasets  # here: `posecast --help` reads no dataset
    from posecast.data.formats.amass import AMASS_DEFAULT_SOURCE_FPS
    from posecast.data.formats.bvh_dataset import BVH_DEFAULT_FPS

    readable = [name for name in list_datasets() if get_dataset(name).reader is not None]
    parser = subparsers.add_parser(
        "prepare",
        help="convert a raw dataset folder into a memory-mapped training store",
        description=textwrap.fill(
            "Convert every motion file of a raw dataset folder (original formats and .npz copies) into "
            "a prepared store: poses.npy (all frames), trans.npy, index.json (each sequence's source frame "
            "rate and stride too). Written atomically.",
            width=_WIDTH,
        ),
        epilog=_datasets_epilog(readable),
        formatter_class=argparse.RawDescriptionHelpFormatter,  # the epilog's one paragraph a dataset
    )
    parser.add_argument(
        "dataset",
        metavar="DATASET",
        help=f"{' | '.join(readable)}: a registered dataset ('posecast list datasets' gives each one's skeleton, "
        "frame rates and file layouts)",
    )
    parser.add_argument(
        "--raw",
        required=True,
        metavar="DIR",
        help="the raw dataset folder (a dataset of one file, as VideoPose3D's .npz: the file or its folder)",
    )
    parser.add_argument(
        "--out", required=True, metavar="DIR", help="the store folder to write (an existing store is replaced)"
    )
    parser.add_argument(
        "--splits",
        metavar="DIR",
        help=f"{_takers('splits')}: folder with training/validation/test_fnames.txt (SPL's lists)",
    )
    parser.add_argument("--seed", type=int, default=0, help="salt of the deterministic hash split (default 0)")
    parser.add_argument(
        "--source-fps",
        type=positive_float,
        default=None,
        help=f"{_takers('source_fps')}: source frame rate of files that store none "
        f"(default {AMASS_DEFAULT_SOURCE_FPS:g})",
    )
    parser.add_argument(
        "--fps",
        type=positive_float,
        default=None,
        help=f"{_takers('fps')}: frame rate of the store (default {BVH_DEFAULT_FPS:g}; "
        "an integer fraction of the source rate keeps every n-th frame)",
    )
    parser.add_argument(
        "--major-joints",
        default=None,
        metavar="A,B,...",
        help=f"{_takers('major_joints')}: comma-separated joints the models predict (default every joint but the root)",
    )
    parser.add_argument(
        "--unit-joint",
        default=None,
        metavar="NAME",
        help=f"{_takers('unit_joint')}: the knee joint whose OFFSET (the thigh) is the length unit "
        "(default: found by name)",
    )
    parser.add_argument(
        "--include",
        default=None,
        metavar="A,B,...",
        help=f"{_takers('include')}: comma-separated actions outside the benchmark to keep in the store "
        "(walking_extra; left out by default, as Li et al. and LTD train without it)",
    )
    for split in ("train", "validation", "test"):
        parser.add_argument(
            f"--{split}-sets",
            default=None,
            metavar="A,B,...",
            help=f"{_takers(split + '_sets')}: the sub-datasets (top folders under --raw) of the {split} split"
            + (
                " (amass-3d's default: the papers' lists; amass's: --splits, else its own deterministic split; "
                "giving any of the three --*-sets leaves the others empty, and none goes with --splits)"
                if split == "train"
                else " (as --train-sets)"
            ),
        )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from posecast.data.datasets import PREPARE_OPTIONS
    from posecast.data.prepare import prepare  # imported on use: `posecast --help` stays fast

    given = options(args, *PREPARE_OPTIONS)  # None: not given
    for name in ("major_joints", "include"):
        if given.get(name) is not None:
            given[name] = [n.strip() for n in given[name].split(",") if n.strip()]
    report = prepare(args.dataset, **options(args, "raw", "out", "seed"), progress=not args.no_progress, **given)
    for line in report.lines():
        print(line)
    return 0
