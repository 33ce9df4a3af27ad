"""What a run reports: ``RUN/log.jsonl``, a tqdm progress bar, and TensorBoard where it is installed."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from posecast.errors import InputError
from posecast.fileio import atomic_write_text, os_reason
from posecast.runs import RunFolder

__all__ = ["RunLogger"]


class RunLogger:
    """One JSON object a line in ``log.jsonl`` (steps, validations, events); only rank 0 writes.

    The progress bar shows loss, learning rate and the last validation score. Where stderr is not
    a terminal (a batch job, a log file) there is no bar: one line every ``every`` steps (loss,
    learning rate, steps/s, ETA) and one per validation instead, naming ``metric`` (the criterion and
    its unit, ``Validator.metric``). TensorBoard scalars go to
    ``RUN/tensorboard`` when ``torch.utils.tensorboard`` can be imported.
    """

    def __init__(self, run_dir: Path, *, enabled: bool, progress: bool, total: int, metric: str = ""):
        self.run = RunFolder(run_dir)
        self.metric = metric
        self.path = self.run.log
        self.enabled, self.progress, self.total = enabled, progress, total
        self._bar = self._tb = self._file = None
        self._postfix: dict[str, str] = {}
        self._t0 = time.perf_counter()
        self._lines = False  # progress as text lines (stderr is not a terminal)
        self._first_step = 0
        self._announced = False  # the first progress line also says the thread count

    def open(self, step: int) -> None:
        if not self.enabled:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "a")  # noqa: SIM115 — open for the run, closed by close()
        except OSError as err:
            raise InputError(f"{self.path}: cannot write the run log ({os_reason(err)})") from None
        if self.progress and _is_terminal(sys.stderr):
            from tqdm.auto import tqdm  # here: only a progress bar loads tqdm

            desc = f"train ({_threads_phrase()})"  # what the command line chose (cli/_threads.py)
            self._bar = tqdm(total=self.total, initial=step, desc=desc, unit="step", dynamic_ncols=True)
        elif self.progress:
            self._lines, self._first_step, self._t_first = True, step, time.perf_counter()
        self._tb = _tensorboard_writer(self.run.tensorboard)

    def step(
        self, step: int, *, loss: float, lr: float, grad_norm: float, epoch: int, every: int, terms: dict | None = None
    ) -> None:
        """One training step; every ``every`` steps a line of ``log.jsonl`` (``terms``: the loss's parts that
        the model reports, ``MotionModel.loss_terms``, logged as ``"terms"``)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(1)
        if step % every and step != 1:
            return
        self._postfix.update(loss=f"{loss:.4g}", lr=f"{lr:.3g}")
        self._refresh()
        if self._lines:
            print(self._progress_line(step, loss=loss, lr=lr), file=sys.stderr, flush=True)
        record = {"step": step, "epoch": epoch, "loss": loss, "lr": lr, "grad_norm": grad_norm}
        if terms:
            record["terms"] = {name: float(value) for name, value in terms.items()}
        self.event(record)
        scalars = {"train/loss": loss, "train/lr": lr, "train/grad_norm": grad_norm}
        self._scalars(step, {**scalars, **{f"train/{name}": value for name, value in record.get("terms", {}).items()}})

    def validation(self, step: int, *, score: float, best: float, bad_rounds: int) -> None:
        if not self.enabled:
            return
        self._postfix["val"] = f"{score:.4g}"
        self._refresh()
        if self._lines:
            named = f"{self.metric}: " if self.metric else ""
            line = f"train: step {step}: validation {named}{score:.4g} (best {best:.4g})"
            print(line, file=sys.stderr, flush=True)
        self.event({"step": step, "validation": score, "best": best, "bad_rounds": bad_rounds})
        self._scalars(step, {"val/score": score})

    def event(self, record: dict) -> None:
        if self._file is None:
            return
        record = {**record, "time": round(time.perf_counter() - self._t0, 3)}
        try:
            self._file.write(json.dumps(record) + "\n")
            self._file.flush()
        except OSError as err:  # a full disk: a torn last line at worst, which --resume drops
            raise InputError(f"{self.path}: cannot write the run log ({os_reason(err)})") from None

    def truncate_after(self, step: int) -> None:
        """Drop lines of steps after ``step`` (a killed run logged past its last checkpoint)."""
        if not self.enabled or not self.path.is_file():
            return
        try:
            text = self.path.read_text()
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"{self.path}: cannot read the run log ({err})") from None
        lines = text.splitlines()
        keep = []
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                if number == len(lines):
                    break  # a torn last line (the disk filled up while logging): dropped
                raise InputError(f"{self.path}:{number}: not a JSON line; the run log is damaged") from None
            if not isinstance(record, dict):
                raise InputError(f"{self.path}:{number}: not a JSON object; the run log is damaged")
            if record.get("step", 0) <= step:
                keep.append(line)
        atomic_write_text(self.path, "".join(line + "\n" for line in keep))

    def close(self) -> None:
        for handle in (self._bar, self._tb, self._file):
            if handle is not None:
                handle.close()
        self._bar = self._tb = self._file = None

    def _progress_line(self, step: int, *, loss: float, lr: float) -> str:
        """``train: step 200/5000 (4%) · loss 0.0123 · lr 0.001 · 3.1 steps/s · ETA 25:48``."""
        elapsed = time.perf_counter() - self._t_first
        rate = (step - self._first_step) / elapsed if elapsed > 0 else 0.0
        eta = _clock((self.total - step) / rate) if rate > 0 else "?"
        first = "" if self._announced else f" · {_threads_phrase()}"  # the first line is the header
        self._announced = True
        return (
            f"train: step {step}/{self.total} ({100 * step / max(self.total, 1):.0f}%) · loss {loss:.4g} · "
            f"lr {lr:.3g} · {rate:.2f} steps/s · ETA {eta}{first}"
        )

    def _refresh(self) -> None:
        if self._bar is not None:
            self._bar.set_postfix(self._postfix, refresh=False)

    def _scalars(self, step: int, values: dict[str, float]) -> None:
        if self._tb is not None:
            for key, value in values.items():
                self._tb.add_scalar(key, value, step)


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def _clock(seconds: float) -> str:
    """``1:02:03`` or ``02:03``."""
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes:02d}:{secs:02d}"


def _tensorboard_writer(folder: Path):
    try:  # optional: TensorBoard is an extra (pip install posecast[tensorboard])
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(folder))


def _threads_phrase() -> str:
    """``2 torch threads``: the count the run computes with (the command line chose it from the idle cores)."""
    import torch  # here: the logger's other lines need no torch

    n = torch.get_num_threads()
    return f"{n} torch thread{'s' if n != 1 else ''}"
