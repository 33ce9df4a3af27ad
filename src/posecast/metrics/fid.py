"""FID of predicted futures (BeLFusion's Human3.6M protocol): the Fréchet distance between Gaussians fitted
to an action classifier's features of the N true futures and of the N·K predicted ones.

The classifier is BeLFusion's (``models/fid_classifier.py`` layout): a GRU (D → 128, 2 layers) over the
predicted frames, then ``tanh(linear1(last output))`` (128 → 30) are the features; ``linear2`` (30 → 15)
is its action head, unused here. Its weights are not redistributable: the user supplies the file
(:func:`load_fid_classifier`). BeLFusion starts the GRU from ``torch.randn`` on every call, so its FID is
random even for fixed predictions: posecast draws that state from stated seeds (``initial_state="random"``,
BeLFusion's protocol; one FID per seed, their spread reported) or starts from zeros (a labelled variant).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from posecast.errors import InputError, all_finite, check_choice
from posecast.fileio import load_torch_file

__all__ = [
    "INITIAL_STATES",
    "FIDClassifier",
    "FeatureMoments",
    "FIDScorer",
    "load_fid_classifier",
    "initial_states",
    "frechet_distance",
]

#: ``random``: BeLFusion's protocol (a seeded normal draw per sequence); ``zeros``: posecast's variant.
INITIAL_STATES = ("random", "zeros")


class FIDClassifier(nn.Module):
    """BeLFusion's action classifier; its state dict keys are ``recurrent.*``, ``linear1.*``, ``linear2.*``."""

    def __init__(self, input_size: int = 48, hidden_size: int = 128, num_layers: int = 2, num_classes: int = 15):
        super().__init__()
        self.recurrent = nn.GRU(input_size, hidden_size, num_layers, batch_first=True)
        self.linear1 = nn.Linear(hidden_size, 30)
        self.linear2 = nn.Linear(30, num_classes)

    def features(self, motion: torch.Tensor, initial: torch.Tensor | None = None) -> torch.Tensor:
        """(B, T, D) futures → (B, 30) features; ``initial`` (layers, B, hidden) the GRU's start (zeros if None)."""
        out, _ = self.recurrent(motion.to(self.linear1.weight.dtype), initial)  # (B, T, hidden)
        return torch.tanh(self.linear1(out[:, -1]))

    def forward(self, motion: torch.Tensor, initial: torch.Tensor | None = None) -> torch.Tensor:
        """(B, T, D) → (B, classes) action logits (not needed for FID)."""
        return self.linear2(self.features(motion, initial))


def load_fid_classifier(path) -> FIDClassifier:
    """BeLFusion's ``h36m_classifier.pth`` (a torch file ``{'model': state_dict}``), read with ``weights_only``;
    the sizes are taken from the tensors. Any other content is one :class:`InputError` naming the file."""
    obj = load_torch_file(path, what="FID classifier")
    state = obj.get("model")
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(f"{path}: not an FID classifier (no 'model' state dict of tensors)")
    try:
        input_size, hidden = state["recurrent.weight_ih_l0"].shape[1], state["recurrent.weight_hh_l0"].shape[1]
        layers = sum(1 for key in state if key.startswith("recurrent.weight_ih_l"))
        model = FIDClassifier(input_size, hidden, layers, state["linear2.weight"].shape[0])
        model.load_state_dict(state)
    except (KeyError, IndexError, RuntimeError) as err:
        problem = str(err).strip().splitlines()[0][:200]
        raise InputError(f"{path}: not BeLFusion's FID classifier layout ({type(err).__name__}: {problem})") from None
    return model.eval()


def initial_states(window_ids, rows_per_window: int, *, layers: int, hidden: int, seed: int, stream: int):
    """(layers, n · rows_per_window, hidden) float32 normal GRU start states, window-major.

    Each window's rows come from their own generator, seeded by (seed, stream, window): the draw does
    not depend on how the windows are chunked. ``stream`` tells the true futures (0) from the samples (1).
    """
    # protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — BeLFusion draws torch.randn(layers, rows,
    # hidden) per call; here the draw is seeded and stated, one independent normal state per sequence.
    blocks = []
    for window in np.asarray(window_ids, dtype=np.int64).tolist():  # a generator per window: chunking-free
        entropy = np.random.SeedSequence([seed, stream, window]).generate_state(2, np.uint32)
        gen = torch.Generator().manual_seed(int(entropy[0]) << 32 | int(entropy[1]))
        blocks.append(torch.randn(rows_per_window, layers, hidden, generator=gen))
    return torch.cat(blocks).transpose(0, 1).contiguous()


class FeatureMoments:
    """Running mean and unbiased covariance of feature rows, merged chunk by chunk in float64 (Chan et al.)."""

    def __init__(self, size: int):
        self.count = 0
        self.mean = torch.zeros(size, dtype=torch.float64)
        self._scatter = torch.zeros(size, size, dtype=torch.float64)  # Σ (x − mean)(x − mean)ᵀ

    def add(self, x: torch.Tensor) -> None:
        x = x.detach().to(device="cpu", dtype=torch.float64)  # (R, F)
        if x.shape[0] == 0:
            return
        mean = x.mean(0)
        centred = x - mean
        delta = mean - self.mean
        total = self.count + x.shape[0]
        self._scatter += centred.T @ centred + torch.outer(delta, delta) * (self.count * x.shape[0] / total)
        self.mean += delta * (x.shape[0] / total)
        self.count = total

    def covariance(self) -> torch.Tensor:
        if self.count < 2:
            raise InputError(f"a covariance needs at least 2 feature rows, got {self.count}")
        return self._scatter / (self.count - 1)


def frechet_distance(mu1, sigma1, mu2, sigma2) -> float:
    """‖μ1 − μ2‖² + Tr(Σ1 + Σ2 − 2 (Σ1 Σ2)^{1/2}), float64, without scipy.

    Tr((Σ1 Σ2)^{1/2}) = Tr((Σ1^{1/2} Σ2 Σ1^{1/2})^{1/2}): the product has the eigenvalues of that symmetric
    positive semi-definite matrix, so two ``eigh`` give the real part of ``scipy.linalg.sqrtm``'s trace
    (rounding's negative eigenvalues clamped to 0).
    """
    mu1, mu2 = (torch.as_tensor(m, dtype=torch.float64) for m in (mu1, mu2))
    s1, s2 = (torch.as_tensor(s, dtype=torch.float64) for s in (sigma1, sigma2))
    if mu1.shape != mu2.shape or s1.shape != s2.shape or s1.shape != (mu1.numel(), mu1.numel()):
        shapes = ", ".join(str(tuple(x.shape)) for x in (mu1, s1, mu2, s2))
        raise InputError(f"means (F,) and covariances (F, F) expected, got {shapes}")
    # protocol: docs/protocols/stochastic.md#cmd-and-fid-human36m — BeLFusion adds 1e-6·I to both covariances only when
    # scipy's sqrtm returns non-finite values (a defective product); this form always has a finite
    # trace (the limit of that regularisation), and 1e-6·I on a rank-deficient covariance would move it
    # by about √1e-6 per missing rank, so none is added.
    value, vector = torch.linalg.eigh(s1)
    root1 = (vector * value.clamp_min(0).sqrt()) @ vector.T  # Σ1^{1/2}
    inner = root1 @ s2 @ root1
    trace_root = torch.linalg.eigvalsh((inner + inner.T) / 2).clamp_min(0).sqrt().sum()
    diff = mu1 - mu2
    return float(diff @ diff + s1.trace() + s2.trace() - 2 * trace_root)


class FIDScorer:
    """FID of K-sample predictions fed in chunks of windows (each window once, any order).

    ``targets`` (N, T, D): the true futures; each chunk's own are featurised with it. ``seeds``: one FID
    per seed of the random initial state (``initial_state="random"``); ``"zeros"`` gives one FID.
    ``rows``: sequences through the GRU at a time (memory ~ rows · T · hidden floats). ``subsets``: ``{name:
    (N,) bool}`` sets of windows with an FID of their own (an averaging rule's windows), from the same features
    (the GRU runs once); ``"all"`` is every window.
    """

    def __init__(
        self,
        classifier: FIDClassifier,
        targets,
        *,
        initial_state: str = "random",
        seeds=(0,),
        rows=1024,
        subsets=None,
    ):
        check_choice("initial_state", initial_state, INITIAL_STATES)
        self.classifier = classifier.eval()
        self.targets = torch.as_tensor(targets)
        if self.targets.ndim != 3 or self.targets.shape[-1] != classifier.recurrent.input_size:
            raise InputError(
                f"targets must have shape (N, T, {classifier.recurrent.input_size}), got {tuple(self.targets.shape)}"
            )
        self.initial_state = initial_state
        self.seeds = tuple(int(s) for s in seeds) if initial_state == "random" else (None,)
        if not self.seeds:
            raise InputError("FID with a random initial state needs at least one seed")
        self.rows = rows
        size = classifier.linear1.out_features
        n = self.targets.shape[0]
        self.subsets = {"all": torch.ones(n, dtype=torch.bool)}
        for name, mask in (subsets or {}).items():
            mask = torch.as_tensor(mask, dtype=torch.bool).cpu()
            if mask.shape != (n,):
                raise InputError(f"FID subset {name!r} must be a (N,) mask of the {n} windows, got {tuple(mask.shape)}")
            self.subsets[name] = mask
        self._moments = {  # (truth, pred) of each subset and seed
            (subset, s): (FeatureMoments(size), FeatureMoments(size)) for subset in self.subsets for s in self.seeds
        }
        self._seen = torch.zeros(n, dtype=torch.bool)

    def add(self, window_ids, pred) -> None:
        """Featurise ``pred`` (n, K, T, D) of the windows ``window_ids`` (n,) and their true futures."""
        ids = torch.as_tensor(np.asarray(window_ids), dtype=torch.int64).flatten()
        pred = torch.as_tensor(pred)
        if pred.ndim != 4 or pred.shape[0] != ids.numel() or pred.shape[2:] != self.targets.shape[1:]:
            raise InputError(
                f"predictions must have shape ({ids.numel()}, K, {', '.join(map(str, self.targets.shape[1:]))}), "
                f"got {tuple(pred.shape)}"
            )
        if bool(self._seen[ids].any()) or ids.unique().numel() != ids.numel():
            raise InputError("a window was given twice: every window is featurised once")
        if not all_finite(pred):
            raise InputError("predictions hold NaN or Inf values")
        self._seen[ids] = True
        k = pred.shape[1]
        for seed in self.seeds:
            truth = self._features(self.targets[ids.to(self.targets.device)], ids, 1, seed, stream=0)  # (n, F)
            samples = self._features(pred.flatten(0, 1), ids, k, seed, stream=1)  # (n·K, F), rows window-major
            for subset, mask in self.subsets.items():
                keep = mask[ids].to(truth.device)
                moments = self._moments[subset, seed]
                moments[0].add(truth[keep])
                moments[1].add(samples.unflatten(0, (-1, k))[keep].flatten(0, 1))

    @torch.no_grad()
    def _features(self, motion: torch.Tensor, ids: torch.Tensor, per_window: int, seed, *, stream: int):
        gru = self.classifier.recurrent
        device = self.classifier.linear1.weight.device
        out = []
        windows = max(1, self.rows // per_window)
        for begin in range(0, ids.numel(), windows):
            rows = slice(begin * per_window, (begin + windows) * per_window)
            initial = None
            if seed is not None:
                initial = initial_states(
                    ids[begin : begin + windows],
                    per_window,
                    layers=gru.num_layers,
                    hidden=gru.hidden_size,
                    seed=seed,
                    stream=stream,
                ).to(device)
            out.append(self.classifier.features(motion[rows].to(device), initial))
        return torch.cat(out)

    def result(self, subset: str = "all") -> dict:
        """``{"initial_state", "seeds", "fid" (one a seed), "mean", "std"}`` of the windows of ``subset`` (all windows
        must have been added); ``std`` is the spread over the seeds' draws (0 for one draw)."""
        if not bool(self._seen.all()):
            raise InputError(f"{int((~self._seen).sum())} of {self._seen.numel()} windows have no predictions yet")
        if subset not in self.subsets:
            raise InputError(f"no FID subset {subset!r}; the scorer has {', '.join(self.subsets)}")
        values = []
        for seed in self.seeds:
            truth, samples = self._moments[subset, seed]
            values.append(frechet_distance(truth.mean, truth.covariance(), samples.mean, samples.covariance()))
        spread = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
        return {
            "initial_state": self.initial_state,
            "seeds": list(self.seeds) if self.initial_state == "random" else None,
            "fid": values,
            "mean": float(np.mean(values)),
            "std": spread,
        }
