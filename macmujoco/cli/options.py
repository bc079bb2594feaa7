"""``--env-option key=value`` on the command line: the values parsed one way everywhere."""

from __future__ import annotations

from typing import Any


def parse_value(text: str) -> int | float | bool | str | None:
    """``"3"`` -> 3, ``"0.5"`` -> 0.5, ``"true"``/``"false"`` -> bool, ``"none"`` -> None,
    anything else stays a string."""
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
