"""Two CPU processes (gloo) train to the weights of one process with the same global batch."""

from __future__ import annotations

import json
import os
import socket
import time

import pytest
import torch
import torch.multiprocessing as mp

from posecast.config import load_config
from posecast.fileio import load_torch_file
from posecast.training.distributed import DistInfo, shard


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker(rank: int, world: int, port: int, cfg, run_dir: str) -> None:
    os.environ.update(
        MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank), WORLD_SIZE=str(world), LOCAL_RANK=str(rank)
    )
    torch.set_num_threads(1)
    from posecast.training.experiment import train_experiment

    train_experiment(cfg, run_dir=run_dir, progress=False)


def test_shards_are_disjoint_and_cover_the_batch():
    rows = [shard(8, DistInfo(rank=r, world_size=4)) for r in range(4)]
    assert [list(range(8))[s] for s in rows] == [[0, 1], [2, 3], [4, 5], [6, 7]]


# two spawned torch processes and a third run: 11–29 s on a shared 2-core machine: slow, run by CI's slow step (.ci/run)
@pytest.mark.slow
def test_two_processes_match_one(tiny_config, tmp_path):
    # No dropout: each rank draws its own masks, so only deterministic models can match exactly.
    cfg = tiny_config(
        "model.rnn.input_dropout=0", "train.max_steps=6", "train.validate_every=3", "train.checkpoint_every=3"
    )
    context = mp.start_processes(
        _worker, args=(2, _free_port(), cfg, str(tmp_path / "ddp")), nprocs=2, join=False, start_method="spawn"
    )
    deadline = time.monotonic() + 300
    while not context.join(timeout=5):
        if time.monotonic() > deadline:
            for process in context.processes:
                process.kill()
            pytest.fail("the two training processes did not finish within 300 s")
    single = os.environ.copy()
    try:
        for key in ("RANK", "WORLD_SIZE", "LOCAL_RANK"):
            os.environ.pop(key, None)
        _worker_single(cfg, str(tmp_path / "one"))
    finally:
        os.environ.clear()
        os.environ.update(single)
    a = load_torch_file(tmp_path / "ddp" / "checkpoints" / "last.pt")
    b = load_torch_file(tmp_path / "one" / "checkpoints" / "last.pt")
    assert a["train"]["step"] == b["train"]["step"] == 6
    for key in b["model"]:
        torch.testing.assert_close(a["model"][key], b["model"][key], rtol=0, atol=1e-5, msg=key)
    assert len(a["train"]["rng"]) == 2  # every rank's random state, for a resume
    # the run says it was distributed, and how the batch was split: config.yaml and log.jsonl
    batch = cfg.data.batch_size
    config = (tmp_path / "ddp" / "config.yaml").read_text()
    assert config.startswith(
        f"# trained by 2 processes (torchrun, backend gloo): data.batch_size {batch} is the global batch, "
        f"{batch // 2} windows a process\n"
    )
    assert load_config(tmp_path / "ddp" / "config.yaml").to_dict() == cfg.to_dict()  # still a config train takes
    first = json.loads((tmp_path / "ddp" / "log.jsonl").read_text().splitlines()[0])
    assert first == {
        "step": 0,
        "distributed": {"world_size": 2, "backend": "gloo", "batch_size": batch, "batch_per_process": batch // 2},
        "time": first["time"],
    }
    single_log = (tmp_path / "one" / "log.jsonl").read_text()
    assert "distributed" not in single_log and not (tmp_path / "one" / "config.yaml").read_text().startswith("#")


def _worker_single(cfg, run_dir):
    from posecast.training.experiment import train_experiment

    train_experiment(cfg, run_dir=run_dir, progress=False)
