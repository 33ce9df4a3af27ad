"""What every scoring command does with its result: print the paper-layout table, optionally write JSON."""

from __future__ import annotations

from posecast.evaluation.tables import format_result
from posecast.fileio import write_json


def show_result(result: dict, *, json_path: str | None) -> int:
    print(format_result(result), end="")
    if json_path:
        write_json(json_path, result)
    return 0
