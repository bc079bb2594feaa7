"""Text and progress-bar overlays drawn into RGB frames (numpy, glyphs from Pillow).

Each distinct string is rasterised once with Pillow and cached as an alpha mask; drawing
is then a few numpy operations on the label's rectangle, so overlays cost well under a
millisecond per frame at 320x240.

The standard rollout overlay (:func:`draw_overlay`) shows, top left, one line per agent
(``robot_0: Push [running]``, coloured by status), then any extra lines, and bottom left
``tick 12   return -1.20``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

Color = tuple[int, int, int]

#: Text colour per macro-action status name (``describe_status(infos[agent]["mac_status"])``).
STATUS_COLORS: dict[str, Color] = {
    "idle": (190, 190, 190),
    "running": (255, 255, 255),
    "succeeded": (110, 235, 110),
    "failed": (255, 100, 100),
    "timed_out": (255, 190, 70),
}
WHITE: Color = (255, 255, 255)


def font_size_for(height: int) -> int:
    """Default font size in pixels for a frame ``height`` pixels tall (11 at 240, 16 at 480)."""
    return max(9, int(round(0.72 * height ** 0.5)))


@lru_cache(maxsize=16)
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


@lru_cache(maxsize=2048)
def _text_mask(text: str, size: int) -> np.ndarray:
    """Alpha mask (uint16 0..255, shape (h, w)) of ``text`` at ``size`` px, with padding."""
    from PIL import Image, ImageDraw

    font = _font(size)
    pad = max(1, size // 6)
    ascent, descent = font.getmetrics()
    width = int(np.ceil(font.getlength(text))) if text else 0
    img = Image.new("L", (width + 2 * pad, ascent + descent + 2 * pad), 0)
    ImageDraw.Draw(img).text((pad, pad), text, fill=255, font=font)
    mask = np.asarray(img, dtype=np.uint16)
    mask.setflags(write=False)
    return mask


def _check_frame(frame: np.ndarray) -> None:
    if not isinstance(frame, np.ndarray) or frame.dtype != np.uint8 or frame.ndim != 3 \
            or frame.shape[2] != 3:
        raise ValueError(
            "frame must be a uint8 numpy array of shape (height, width, 3); got "
            f"{type(frame).__name__} {getattr(frame, 'dtype', '')} {getattr(frame, 'shape', '')}"
        )


def draw_text(frame: np.ndarray, text: str, x: int, y: int, *, color: Color = WHITE,
              size: int | None = None, background: bool = True) -> tuple[int, int]:
    """Draw ``text`` in place with its top-left corner at pixel (x, y).

    ``background`` darkens the text's box to half brightness for legibility. Text is
    clipped at the frame border. Returns the (width, height) of the box in pixels.
    """
    _check_frame(frame)
    size = size or font_size_for(frame.shape[0])
    mask = _text_mask(str(text), int(size))
    mh, mw = mask.shape
    H, W = frame.shape[:2]
    x0, y0 = max(0, x), max(0, y)
    x1, y1 = min(W, x + mw), min(H, y + mh)
    if x1 <= x0 or y1 <= y0:
        return mw, mh
    region = frame[y0:y1, x0:x1]
    a = mask[y0 - y:y1 - y, x0 - x:x1 - x, None]
    if background:
        region >>= 1
    col = np.asarray(color, dtype=np.uint16)
    region[...] = (region.astype(np.uint16) * (255 - a) + col * a) // 255
    return mw, mh


@dataclass(frozen=True)
class AgentLabel:
    """What the overlay shows for one agent: its name, macro-action and status."""

    agent: str
    action: str
    status: str

    @property
    def text(self) -> str:
        return f"{self.agent}: {self.action} [{self.status}]"


def status_label(status: Any) -> str:
    """The name of a ``mac_status`` entry: its code's name (``"running"``, ...), or the
    name itself when it is already one."""
    if isinstance(status, str):
        return status
    from macmujoco.status import describe_status

    return describe_status(status)


def agent_labels(env: Any, infos: dict[str, dict]) -> list[AgentLabel]:
    """Labels from a MacroEnv and its last ``infos``: ``env.action_names[i][cur_mac]``.

    Before the first step (``cur_mac == -1``) the action shows as ``-``.
    """
    out = []
    for i, agent in enumerate(env.possible_agents):
        info = infos[agent]
        cur = int(info["cur_mac"])
        action = env.action_names[i][cur] if cur >= 0 else "-"
        out.append(AgentLabel(agent, action, status_label(info["mac_status"])))
    return out


def draw_overlay(frame: np.ndarray, labels: Sequence[AgentLabel] = (), *,
                 tick: int | None = None, episode_return: float | None = None,
                 lines: Iterable[str] = (), size: int | None = None,
                 copy: bool = True) -> np.ndarray:
    """Draw the rollout overlay; return the frame (a copy unless ``copy=False``).

    ``labels``: one line per agent, top left, coloured by status. ``lines``: extra
    free-form white lines below them. ``tick`` and ``episode_return``: the bottom line
    ``tick T   return R`` (either may be None to leave it out).
    """
    _check_frame(frame)
    if copy:
        frame = frame.copy()
    size = size or font_size_for(frame.shape[0])
    margin = max(2, size // 3)
    y = margin
    for label in labels:
        color = STATUS_COLORS.get(label.status, WHITE)
        y += draw_text(frame, label.text, margin, y, color=color, size=size)[1]
    for line in lines:
        y += draw_text(frame, line, margin, y, size=size)[1]
    parts = []
    if tick is not None:
        parts.append(f"tick {int(tick)}")
    if episode_return is not None:
        parts.append(f"return {float(episode_return):.2f}")
    if parts:
        h = _text_mask("tick", size).shape[0]
        draw_text(frame, "   ".join(parts), margin, frame.shape[0] - h - margin, size=size)
    return frame


def progress_bar(frame: np.ndarray, done: int, current: float, total: int, *,
                 x: int | None = None, y: int | None = None, width: int | None = None,
                 height: int | None = None, label: str | None = None,
                 color: Color = (80, 200, 255)) -> np.ndarray:
    """Draw, in place, a bar of ``total`` segments: ``done`` full, the next ``current`` full.

    E.g. the Warehouse human at step 3 of 4 and halfway through it:
    ``progress_bar(frame, 2, 0.5, 4, label="human")``. ``current`` is the fraction
    (0..1) of the segment in progress. Position and size in pixels default to the
    bottom-right corner (the tick line is bottom left), a quarter of the frame wide. ``label`` is drawn left of the bar.
    Returns ``frame``.
    """
    _check_frame(frame)
    if isinstance(total, bool) or not isinstance(total, (int, np.integer)) or total < 1:
        raise ValueError(f"total={total!r} must be an integer >= 1 (number of segments)")
    if isinstance(done, bool) or not isinstance(done, (int, np.integer)) or not 0 <= done <= total:
        raise ValueError(f"done={done!r} must be an integer in [0, total={total}]")
    if not np.isfinite(current) or not 0.0 <= current <= 1.0:
        raise ValueError(f"current={current!r} must be a fraction in [0, 1]")
    H, W = frame.shape[:2]
    size = font_size_for(H)
    width = width or max(total * 4, W // 4)
    height = height or max(4, size)
    margin = max(2, size // 3)
    x = W - width - margin if x is None else x
    y = H - height - margin if y is None else y
    if label:
        lh, lw = _text_mask(label, size).shape
        draw_text(frame, label, x - lw - margin, y + (height - lh) // 2, size=size)
    x0, y0, x1, y1 = max(0, x), max(0, y), min(W, x + width), min(H, y + height)
    if x1 <= x0 or y1 <= y0:
        return frame
    frame[y0:y1, x0:x1] >>= 2  # dark trough
    filled = x + int(round(width * min(total, done + (current if done < total else 0.0)) / total))
    fx1 = min(x1, filled)
    if fx1 > x0:
        frame[y0:y1, x0:fx1] = color
    for k in range(1, total):  # segment separators
        sx = x + (width * k) // total
        if x0 <= sx < x1:
            frame[y0:y1, sx] = (0, 0, 0)
    # 1-pixel white frame around the bar
    frame[y0, x0:x1] = WHITE
    frame[y1 - 1, x0:x1] = WHITE
    frame[y0:y1, x0] = WHITE
    frame[y0:y1, x1 - 1] = WHITE
    return frame


def paste_inset(frame: np.ndarray, inset: np.ndarray, x: int, y: int, *,
                border: Color = WHITE) -> np.ndarray:
    """Copy ``inset`` (an RGB frame) into ``frame`` in place with its top-left corner at
    pixel (x, y), inside a 1-pixel ``border``; parts outside ``frame`` are cut off.
    Returns ``frame``."""
    _check_frame(frame)
    _check_frame(inset)
    H, W = frame.shape[:2]
    h, w = inset.shape[:2]
    x0, y0, x1, y1 = max(0, x), max(0, y), min(W, x + w), min(H, y + h)
    if x1 <= x0 or y1 <= y0:
        return frame
    frame[y0:y1, x0:x1] = inset[y0 - y:y1 - y, x0 - x:x1 - x]
    bx0, by0, bx1, by1 = max(0, x - 1), max(0, y - 1), min(W - 1, x + w), min(H - 1, y + h)
    frame[by0, bx0:bx1 + 1] = border
    frame[by1, bx0:bx1 + 1] = border
    frame[by0:by1 + 1, bx0] = border
    frame[by0:by1 + 1, bx1] = border
    return frame
