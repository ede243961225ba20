"""Conditional Imitation Learning (CoIL): one network, one output branch per driving mode.

Architecture (the seed report's): input 4 -> shared Linear 128 -> ReLU -> Linear 128
-> ReLU, then one branch per mode (Linear 128 -> 64 -> ReLU -> Linear 1) and tanh, so
the throttle is in [-1, 1]. A sample trains the branch of its mode (Codevilla et al.
2018); with ``relabel_all_modes`` every visited state also trains the other
branches on their own experts' labels (the experts are functions of the state, so
the labels are free; one trunk pass per state feeds all branches, and a batch is
256 states), which keeps each branch right on the states the other modes
lead to -- the states a mode-switching high level visits.

``bc`` (H-ReIL's IL baseline) is the same network with a single branch, trained on
the mixed-mode labels with no mode input.

The input size and the modes are the data's: the seed scenario's 4-value observation
and its three modes (:data:`nearaccident.experts.MODES`), or the family's 35-value
stacked frames and two modes (:mod:`nearaccident.training`). The model file
names its modes; :func:`load` gives them back as ``net.modes``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from benchmarks.errors import ModelFileError
from benchmarks.learners.modelio import (
    check_state_shapes,
    load_model,
    meta_state_shapes,
    save_model,
)
from benchmarks.progress import Progress, null_progress
from nearaccident.data import Dataset
from nearaccident.experts import MODES, mode_index, mode_shares

KIND = "nearaccident-coil"


@dataclass(frozen=True)
class CoILConfig:
    """CoIL training settings (the seed's: Adam 1e-3, batch 256, 15 epochs, MSE).

    Attributes:
        hidden: width of the two shared layers.
        branch_hidden: width of each branch's hidden layer.
        lr: Adam learning rate.
        batch_size: minibatch size.
        max_epochs: epoch limit.
        patience: stop after this many epochs without a better validation loss
            (the best epoch's weights are kept).
        relabel_all_modes: also train every branch on every state (see module docs).
    """

    hidden: int = 128
    branch_hidden: int = 64
    lr: float = 1e-3
    batch_size: int = 256
    max_epochs: int = 15
    patience: int = 3
    relabel_all_modes: bool = True


class CoILNet(nn.Module):
    """Shared trunk and per-mode branches; ``forward(obs, mode) -> throttle``.

    Args:
        n_modes: number of branches (3 for CoIL, 1 for BC).
        hidden: trunk width.
        branch_hidden: branch hidden width.
        obs_dim: observation size.
    """

    def __init__(self, n_modes: int = len(MODES), hidden: int = 128, branch_hidden: int = 64, obs_dim: int = 4) -> None:
        super().__init__()
        self.n_modes, self.hidden, self.branch_hidden, self.obs_dim = n_modes, hidden, branch_hidden, obs_dim
        # The branches' mode names: the seed's for a 3-branch net, else none until load reads the model file.
        self.modes: tuple[str, ...] = tuple(MODES) if n_modes == len(MODES) else ()
        self.trunk = nn.Sequential(nn.Linear(obs_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.branches = nn.ModuleList(
            nn.Sequential(nn.Linear(hidden, branch_hidden), nn.ReLU(), nn.Linear(branch_hidden, 1))
            for _ in range(n_modes)
        )

    def all_modes(self, obs: torch.Tensor) -> torch.Tensor:
        """Throttles of every branch, shape ``(batch, n_modes)``."""
        features = self.trunk(obs)
        return torch.tanh(torch.cat([b(features) for b in self.branches], dim=-1))

    def forward(self, obs: torch.Tensor, mode: torch.Tensor) -> torch.Tensor:
        """Throttle of branch ``mode[i]`` for ``obs[i]``, shape ``(batch,)``."""
        return self.all_modes(obs).gather(-1, mode.long().view(-1, 1)).squeeze(-1)

    def arch(self) -> dict[str, int]:
        """The constructor arguments, as plain data."""
        return {
            "n_modes": self.n_modes,
            "hidden": self.hidden,
            "branch_hidden": self.branch_hidden,
            "obs_dim": self.obs_dim,
        }

    def numpy_policy(self) -> Callable[[np.ndarray, int], float]:
        """A fast numpy forward ``policy(obs, mode) -> throttle`` for one observation (no torch overhead)."""
        sd = {k: v.detach().cpu().numpy().astype(np.float64) for k, v in self.state_dict().items()}
        w1, b1, w2, b2 = sd["trunk.0.weight"], sd["trunk.0.bias"], sd["trunk.2.weight"], sd["trunk.2.bias"]
        heads = [
            (
                sd[f"branches.{i}.0.weight"],
                sd[f"branches.{i}.0.bias"],
                sd[f"branches.{i}.2.weight"],
                sd[f"branches.{i}.2.bias"],
            )
            for i in range(self.n_modes)
        ]

        def policy(obs: np.ndarray, mode: int) -> float:
            x = np.asarray(obs, dtype=np.float64).reshape(-1)
            h = np.maximum(w2 @ np.maximum(w1 @ x + b1, 0.0) + b2, 0.0)
            hw1, hb1, hw2, hb2 = heads[mode]
            return float(np.tanh(hw2 @ np.maximum(hw1 @ h + hb1, 0.0) + hb2)[0])

        return policy


def _tensors(
    dataset: Dataset, mask: np.ndarray, n_modes: int, relabel: bool
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    a = dataset.arrays
    obs = a["obs"][mask]
    if n_modes == 1:
        return torch.as_tensor(obs), torch.zeros(len(obs), dtype=torch.long), torch.as_tensor(a["action"][mask])
    if relabel:  # every branch's label at every state: targets (N, n_modes), modes unused
        return (
            torch.as_tensor(obs),
            torch.full((len(obs),), -1, dtype=torch.long),
            torch.as_tensor(a["actions_all"][mask]),
        )
    return torch.as_tensor(obs), torch.as_tensor(a["mode"][mask], dtype=torch.long), torch.as_tensor(a["action"][mask])


def train(
    dataset: Dataset,
    config: CoILConfig,
    seed: int,
    *,
    n_modes: int = len(MODES),
    progress: Progress | None = None,
) -> tuple[CoILNet, list[dict[str, float]]]:
    """Train a CoIL (``n_modes=3``) or BC (``n_modes=1``) network on ``dataset``.

    Uses the dataset's episode split; validation loss is the MSE on the held-out
    episodes' own labels (each sample's mode, or the mixed label for BC).

    Returns:
        The network with its best-validation weights, and one row per epoch
        (``epoch``, ``train_loss``, ``val_loss``, ``const_val_loss``, ``seconds``).
        ``const_val_loss`` is the validation MSE of the best constant predictor
        (the training-label mean), the floor a useful network must beat.
    """
    progress = progress or null_progress
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    train_mask, val_mask = dataset.split()
    x_tr, m_tr, y_tr = _tensors(dataset, train_mask, n_modes, config.relabel_all_modes)
    x_va, m_va, y_va = _tensors(dataset, val_mask, n_modes, relabel=False)
    const_val = float(torch.mean((y_va - y_tr.mean()) ** 2))  # best constant: the training-label mean
    net = CoILNet(n_modes, config.hidden, config.branch_hidden, obs_dim=x_tr.shape[1])
    opt = torch.optim.Adam(net.parameters(), lr=config.lr)
    best, best_state, stale, history = float("inf"), None, 0, []
    start = time.perf_counter()
    for epoch in range(1, config.max_epochs + 1):
        net.train()
        order = torch.as_tensor(rng.permutation(len(x_tr)))
        total = 0.0
        for i in range(0, len(order), config.batch_size):
            idx = order[i : i + config.batch_size]
            if y_tr.dim() == 2:  # relabelled: one trunk pass trains all branches on their own labels
                loss = torch.mean((net.all_modes(x_tr[idx]) - y_tr[idx]) ** 2)
            else:
                loss = torch.mean((net(x_tr[idx], m_tr[idx]) - y_tr[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        net.eval()
        with torch.no_grad():
            val = float(torch.mean((net(x_va, m_va) - y_va) ** 2)) if len(x_va) else float("nan")
        history.append(
            {
                "epoch": epoch,
                "train_loss": total / len(order),
                "val_loss": val,
                "const_val_loss": const_val,
                "seconds": time.perf_counter() - start,
            }
        )
        progress(epoch, config.max_epochs, "coil" if n_modes > 1 else "bc")
        if val < best - 1e-7:
            best, stale = val, 0
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        else:
            stale += 1
            if stale >= config.patience:
                break
    if best_state is not None:
        net.load_state_dict(best_state)
    net.eval()
    return net, history


def save(
    directory: str | Path, net: CoILNet, config: CoILConfig, name: str = "coil", modes: tuple[str, ...] | None = None
) -> Path:
    """Write the network weights-only (:mod:`benchmarks.learners.modelio`).

    Args:
        modes: the branches' mode names, in branch order (default: the seed's
            :data:`~nearaccident.experts.MODES`; a single-branch net is ``["mixed"]``).

    Raises:
        ModelFileError: ``modes`` does not name one mode per branch.
    """
    if net.n_modes == 1:
        names = ["mixed"]
    else:
        names = list(MODES if modes is None else modes)
        if len(names) != net.n_modes:
            raise ModelFileError(f"a CoIL net with {net.n_modes} branches needs {net.n_modes} mode names, got {names}")
    return save_model(
        directory,
        name,
        net.state_dict(),
        kind=KIND,
        config={"arch": net.arch(), "train": asdict(config), "modes": names},
    )


def load(directory: str | Path, name: str = "coil") -> CoILNet:
    """Rebuild a network saved by :func:`save`.

    Raises:
        ModelFileError: missing, corrupt or foreign file, or weights that do not fit the stored architecture.
    """
    loaded = load_model(directory, name, kind=KIND)
    try:
        arch = loaded.config["arch"]
        # Checked on torch's meta device first: an edited arch is refused before it is allocated.
        check_state_shapes(
            meta_state_shapes(lambda: CoILNet(**arch)), loaded.tensors, source=f"{Path(directory) / name}.safetensors"
        )
        net = CoILNet(**arch)
        net.load_state_dict(loaded.tensors, strict=True)
        modes = [str(m) for m in loaded.config.get("modes", MODES)]
        if net.n_modes > 1 and len(modes) != net.n_modes:
            raise KeyError(f"'modes' names {len(modes)} modes for {net.n_modes} branches")
        net.modes = tuple(modes) if net.n_modes > 1 else ()
    except (KeyError, TypeError, RuntimeError) as exc:
        raise ModelFileError(
            f"{Path(directory) / name}.safetensors does not fit its stored architecture: {exc}"
        ) from exc
    net.eval()
    return net


class CoILAgent:
    """The CoIL network held in one mode (``coil-<mode>``), or the BC network (``mode=None``).

    Args:
        model_dir: a directory holding ``coil`` (or ``bc``) model files, written by
            the ``coil-*``, ``bc`` or ``hrl`` trainers.
        mode: mode name or index, or ``None`` for the single-branch BC net.
        name: model file stem.
    """

    def __init__(self, model_dir: str | Path, mode: str | int | None, name: str = "coil") -> None:
        self.net = load(model_dir, name)
        if mode is None:
            self.mode = 0
        elif self.net.modes == tuple(MODES):
            self.mode = mode_index(mode)
        elif mode in self.net.modes:
            self.mode = self.net.modes.index(mode)
        elif isinstance(mode, int | np.integer) and not isinstance(mode, bool) and 0 <= int(mode) < self.net.n_modes:
            self.mode = int(mode)
        else:
            raise ModelFileError(
                f"{model_dir}/{name} has modes {list(self.net.modes)}; mode {mode!r} is not one of them"
            )
        if self.mode >= self.net.n_modes:
            raise ModelFileError(
                f"{model_dir}/{name} has {self.net.n_modes} branch(es); mode {mode!r} does not exist in it"
            )
        self._policy = self.net.numpy_policy()

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The branch's throttle as a ``(1,)`` float32 array."""
        return np.array([self._policy(observation, self.mode)], dtype=np.float32), state

    def episode_metrics(self) -> dict[str, float]:
        """Mode shares (all in the held mode) for CoIL; nothing for BC."""
        if self.net.n_modes == 1 or not self.net.modes:
            return {}
        counts = np.zeros(len(self.net.modes))
        counts[self.mode] = 1
        return mode_shares(counts, self.net.modes)
