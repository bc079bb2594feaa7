"""Atomic, ``weights_only``-loadable checkpoints of a training run.

A checkpoint is one ``torch.save`` file holding only tensors, Python scalars, strings,
lists, tuples and dicts, so it loads with ``torch.load(path, weights_only=True)`` (no
arbitrary code runs on load). NumPy arrays and scalars, which ``weights_only`` refuses,
are stored as tagged byte tensors (:func:`encode`) and restored exactly, dtype and shape
included (:func:`decode`).

Files are written atomically: to a temporary file in the same directory, flushed and
``fsync``-ed, then ``os.replace``-d onto the final name (and the directory is synced),
so a run killed at any moment leaves either the previous or the new checkpoint, never a
truncated one. Names are ``checkpoints/ep0001000.pt`` (the training episode count);
only the newest ``keep`` files are kept.
"""

from __future__ import annotations

import os
import random
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

_ND = "__ndarray__"
_NS = "__npscalar__"
_NAME = re.compile(r"^ep(\d{7,})\.pt$")
FORMAT_VERSION = 1


# ------------------------------------------------------------------ encoding
def _bytes_tensor(a: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(a).reshape(-1).view(np.uint8).copy())


def encode(obj: Any) -> Any:
    """Recursively replace NumPy arrays/scalars with ``weights_only``-safe tagged dicts."""
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise TypeError("cannot checkpoint a NumPy array of dtype object")
        return {_ND: _bytes_tensor(obj), "dtype": obj.dtype.str, "shape": list(obj.shape)}
    if isinstance(obj, np.generic):
        a = np.asarray(obj)
        return {_NS: _bytes_tensor(a), "dtype": a.dtype.str}
    if isinstance(obj, dict):
        return {k: encode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [encode(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(encode(v) for v in obj)
    return obj


def decode(obj: Any) -> Any:
    """Inverse of :func:`encode`."""
    if isinstance(obj, dict):
        if _ND in obj:
            raw = obj[_ND].numpy().tobytes()
            return np.frombuffer(raw, dtype=np.dtype(obj["dtype"])).reshape(obj["shape"]).copy()
        if _NS in obj:
            raw = obj[_NS].numpy().tobytes()
            return np.frombuffer(raw, dtype=np.dtype(obj["dtype"]))[0]
        return {k: decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(decode(v) for v in obj)
    return obj


# ------------------------------------------------------------- global RNGs
def global_rng_state() -> dict[str, Any]:
    """The states of Python's ``random``, NumPy's legacy global RNG and torch's CPU RNG."""
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
    }


def set_global_rng_state(state: dict[str, Any]) -> None:
    """Restore what :func:`global_rng_state` returned."""
    random.setstate(_to_tuple(state["python"]))
    np.random.set_state(tuple(state["numpy"]))
    torch.set_rng_state(state["torch"])


def _to_tuple(x: Any) -> Any:
    return tuple(_to_tuple(v) for v in x) if isinstance(x, (list, tuple)) else x


# --------------------------------------------------------------- file I/O
def atomic_save(obj: Any, path: str | Path) -> Path:
    """``torch.save(encode(obj))`` to ``path`` atomically (temp file, fsync, os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            torch.save(encode(obj), f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def load(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint with ``weights_only=True`` and decode its NumPy values."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {str(path)!r} does not exist")
    obj = torch.load(path, map_location="cpu", weights_only=True)
    return decode(obj)


def checkpoint_path(run_dir: str | Path, episode: int) -> Path:
    """``run_dir/checkpoints/ep{episode:07d}.pt``."""
    return Path(run_dir) / "checkpoints" / f"ep{episode:07d}.pt"


def list_checkpoints(run_dir: str | Path) -> list[tuple[int, Path]]:
    """(episode, path) of the run's checkpoints, oldest first."""
    d = Path(run_dir) / "checkpoints"
    if not d.is_dir():
        return []
    found = []
    for p in d.iterdir():
        m = _NAME.match(p.name)
        if m:
            found.append((int(m.group(1)), p))
    return sorted(found)


def latest_checkpoint(run_dir: str | Path) -> Path:
    """Path of the newest checkpoint of ``run_dir`` (FileNotFoundError if none, saying
    whether the directory itself is missing)."""
    if not Path(run_dir).is_dir():
        what = "is not a directory" if Path(run_dir).exists() else "does not exist"
        raise FileNotFoundError(f"run directory {str(run_dir)!r} {what}")
    found = list_checkpoints(run_dir)
    if not found:
        raise FileNotFoundError(
            f"no checkpoint in {str(Path(run_dir) / 'checkpoints')!r} (is {str(run_dir)!r} "
            "a training run directory?)"
        )
    return found[-1][1]


def save_checkpoint(run_dir: str | Path, episode: int, obj: dict[str, Any],
                    keep: int = 2) -> Path:
    """Write ``obj`` as the checkpoint of ``episode``; delete all but the newest ``keep``."""
    path = atomic_save({"format": FORMAT_VERSION, **obj}, checkpoint_path(run_dir, episode))
    for _, old in list_checkpoints(run_dir)[:-keep] if keep > 0 else []:
        old.unlink(missing_ok=True)
    return path
