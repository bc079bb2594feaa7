"""The environment a run's configuration names (:func:`make_env`).

One factory for the trainer, its collector workers (a module-level function, so it
pickles into a spawned process), evaluation, videos and the benchmarks; below all of
them, so none imports another to get it.
"""

from __future__ import annotations

from typing import Any

import macmujoco
from learners.config import Config
from macmujoco.registry import portable_options


def make_env(cfg: Config, *, backend: str | None = None, env_options: dict | None = None,
             render_mode: str | None = None) -> Any:
    """The env of ``cfg`` (optionally on another backend, without the physics clock
    options that backend does not take, and / or with other options)."""
    kw = cfg.env_kwargs()
    if backend is not None and backend != kw["backend"]:
        kw = {**portable_options(cfg.env, backend, kw), "backend": backend}
    if env_options:
        kw.update(env_options)
    if render_mode is not None:
        kw["render_mode"] = render_mode
    try:
        return macmujoco.make(cfg.env, **kw)
    except TypeError as exc:  # an unknown env option: a user error, not a bug
        raise ValueError(f"cannot create {cfg.env} ({kw['backend']}) with options "
                         f"{ {k: v for k, v in kw.items() if k != 'backend'} }: {exc}") from None
