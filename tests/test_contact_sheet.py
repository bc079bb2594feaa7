"""eval.contact_sheet: evenly spaced frames of a video in one PNG grid."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from eval.contact_sheet import contact_sheet, pick_indices
from macmujoco.render import write_video


def test_pick_indices_spans_the_video_without_its_end_hold():
    assert pick_indices(101, 5, hold=10) == [0, 22, 45, 68, 90]
    assert pick_indices(3, 9) == [0, 1, 2]
    assert pick_indices(10, 1) == [9]
    with pytest.raises(ValueError, match="frames=0"):
        pick_indices(10, 0)


def test_sheet_is_a_grid_of_the_picked_frames(tmp_path):
    frames = [np.full((48, 64, 3), 8 * k, np.uint8) for k in range(30)]
    video = write_video(tmp_path / "v.gif", frames, fps=10)
    out = contact_sheet(video, tmp_path / "sheet.png", frames=4, cols=2, tile_width=64)
    sheet = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert sheet.shape == (2 * 48 + 4, 2 * 64 + 4, 3)
    # the end hold at 10 fps is 10 frames: frames 0, 6, 13, 19 are picked
    picked = pick_indices(30, 4, hold=10)
    assert picked == [0, 6, 13, 19]
    for k, i in enumerate(picked):
        r, c = divmod(k, 2)
        tile = sheet[r * 52:r * 52 + 48, c * 68:c * 68 + 64]
        assert abs(np.median(tile) - 8 * i) <= 3, (k, i)
    with pytest.raises(ValueError, match="png"):
        contact_sheet(video, tmp_path / "sheet.jpg")
