"""DistributedDataParallel plumbing: one process per device, started by ``torchrun``.

``torchrun`` sets ``RANK``, ``WORLD_SIZE`` and ``LOCAL_RANK``; without them the run is a single
process and every function here is a no-op. The backend is NCCL on GPUs and gloo on CPUs; each
process uses the device of its ``LOCAL_RANK``. Every rank draws the same global batch from the same
seeded sampler and trains on its own contiguous slice of it, so N processes see exactly the
samples one process would.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

import torch
import torch.distributed as dist

from posecast.errors import InputError

__all__ = ["DistInfo", "setup_distributed", "teardown_distributed", "resolve_device", "shard", "broadcast_float"]


@dataclass(frozen=True)
class DistInfo:
    rank: int = 0
    world_size: int = 1
    local_rank: int = 0
    backend: str | None = None  # "gloo" (CPU) or "nccl" (GPU) once the process group is joined

    def describe(self, batch_size: int) -> dict:
        """What a distributed run's log says of it: processes, backend, the global batch and each process's rows."""
        return {
            "world_size": self.world_size,
            "backend": self.backend,
            "batch_size": batch_size,
            "batch_per_process": batch_size // self.world_size,
        }

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def resolve_device(name: str, *, local_rank: int = 0) -> torch.device:
    """``"auto"`` → the GPU of ``local_rank`` if there is one, else the CPU; ``"cuda"`` → ``cuda:local_rank``."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda":
        if not torch.cuda.is_available():
            raise InputError(
                "train.device=cuda, but this torch build finds no CUDA device; use train.device=cpu or auto"
            )
        if local_rank >= torch.cuda.device_count():
            raise InputError(f"LOCAL_RANK {local_rank}: this machine has only {torch.cuda.device_count()} CUDA devices")
        return torch.device("cuda", local_rank)
    return torch.device(name)


def setup_distributed(device_name: str = "auto") -> tuple[DistInfo, torch.device]:
    """Join the process group ``torchrun`` describes (if any) and pick this rank's device."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    info = DistInfo(int(os.environ.get("RANK", "0")), world, int(os.environ.get("LOCAL_RANK", "0")))
    device = resolve_device(device_name, local_rank=info.local_rank)
    if info.enabled and not dist.is_initialized():
        if device.type == "cuda":
            torch.cuda.set_device(device)
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    if info.enabled:
        info = dataclasses.replace(info, backend=str(dist.get_backend()))
    return info, device


def teardown_distributed() -> None:
    """Leave the process group once every rank got there (none may still be receiving)."""
    if dist.is_available() and dist.is_initialized():
        dist.barrier()
        dist.destroy_process_group()


def shard(batch_size: int, info: DistInfo) -> slice:
    """This rank's rows of a global batch; the batch must split evenly over the ranks."""
    if batch_size % info.world_size:
        raise ValueError(f"batch size {batch_size} does not split over {info.world_size} processes")
    per = batch_size // info.world_size
    return slice(info.rank * per, (info.rank + 1) * per)


def broadcast_float(value: float, info: DistInfo, *, device: torch.device) -> float:
    """Rank 0's ``value`` on every rank (validation runs on rank 0 only)."""
    if not info.enabled:
        return value
    t = torch.tensor([value], dtype=torch.float64, device=device)
    dist.broadcast(t, src=0)
    return float(t.item())
