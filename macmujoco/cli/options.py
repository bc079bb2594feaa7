"""``--env-option key=value`` on the command line: the values parsed one way everywhere."""

from __future__ import annotations

from typing import Any

import yaml


def parse_value(text: str) -> Any:
    """``"3"`` -> 3, ``"0.5"`` / ``"1e-3"`` -> float, ``"true"``/``"false"`` -> bool,
    ``"none"`` -> None, ``"[160, 120]"`` / ``"{a: 1}"`` -> list / dict (YAML flow), anything
    else stays a string."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    if text.strip()[:1] in ("[", "{"):
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError:
            raise ValueError(f"{text!r} is not a valid list or mapping") from None
    return text


def parse_env_options(items: list[str] | None) -> dict[str, Any]:
    """Parse ``["key=value", ...]`` (values via :func:`parse_value`) into a dict."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ValueError(f"--env-option {item!r} must look like key=value (e.g. horizon=50)")
        if key in out:
            raise ValueError(f"--env-option {key!r} is given twice")
        out[key] = parse_value(value)
    return out
