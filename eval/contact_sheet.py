"""Contact sheets: a grid of evenly spaced frames of a video, as one small PNG.

A quick way to look at a whole rollout at once (and to keep a picture of each domain
in the docs without committing videos)::

    macmujoco rollout BoxPushing-v0 --grid-size 6 --seed 0 --video /tmp/bp.mp4
    python -m eval.contact_sheet /tmp/bp.mp4 docs/contact_sheets/box_pushing.png

Frames are taken at ``frames`` evenly spaced times from the first frame to the last
one before the video's end hold (:data:`macmujoco.policies.recording.HOLD_LAST_S`),
scaled to ``tile_width`` px wide, laid out ``cols`` per row with each frame's time (s)
in its top-right corner, and saved as a 256-colour PNG (a few hundred KB).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from macmujoco.policies.recording import HOLD_LAST_S, fit_frame
from macmujoco.render.overlay import draw_text, font_size_for
from macmujoco.render.video import check_video_path

#: gap between tiles (px) and its colour
GAP, GAP_COLOR = 4, (30, 30, 30)


def pick_indices(n_frames: int, frames: int, hold: int = 0) -> list[int]:
    """``frames`` evenly spaced frame indices from 0 to the last frame before a final
    ``hold`` of repeated frames (all of them when there are fewer)."""
    if frames < 1:
        raise ValueError(f"frames={frames!r} must be >= 1")
    last = max(0, n_frames - 1 - hold)
    if frames == 1:
        return [last]
    return sorted({int(round(k * last / (frames - 1))) for k in range(frames)})


def contact_sheet(video: str | Path, out: str | Path, *, frames: int = 9, cols: int = 3,
                  tile_width: int = 320) -> Path:
    """Write the contact sheet of ``video`` (.mp4/.gif) to ``out`` (.png); return it."""
    import imageio.v3 as iio
    from PIL import Image

    video = check_video_path(video)
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"out={str(out)!r} must be a .png file")
    if cols < 1 or tile_width < 16:
        raise ValueError(f"cols={cols!r} must be >= 1 and tile_width={tile_width!r} >= 16 px")
    meta = iio.immeta(video)  # MP4: fps; GIF: duration (ms per frame)
    fps = float(meta.get("fps") or (1000.0 / meta["duration"] if meta.get("duration") else 0.0))
    n = sum(1 for _ in iio.imiter(video))  # first pass: count (frames are not kept)
    if n == 0:
        raise ValueError(f"{str(video)!r} has no frames")
    hold = int(round(HOLD_LAST_S * fps)) if fps > 0 else 0
    wanted = pick_indices(n, frames, hold)
    tiles = []
    for i, frame in enumerate(iio.imiter(video)):
        if i in wanted:
            h, w = frame.shape[:2]
            tile = fit_frame(np.ascontiguousarray(frame[..., :3]),
                             (tile_width, max(1, round(tile_width * h / w))))
            stamp = f"{i / fps:.1f} s" if fps > 0 else f"frame {i}"
            size = font_size_for(tile.shape[0])
            tw, _ = draw_text(np.zeros((1, 1, 3), np.uint8), stamp, 0, 0, size=size)  # measure
            draw_text(tile, stamp, tile.shape[1] - tw - 2, 2, size=size)
            tiles.append(tile)
    rows = -(-len(tiles) // cols)
    th, tw = tiles[0].shape[:2]
    sheet = np.empty((rows * th + (rows - 1) * GAP, cols * tw + (cols - 1) * GAP, 3), np.uint8)
    sheet[:] = GAP_COLOR
    for k, tile in enumerate(tiles):
        r, c = divmod(k, cols)
        sheet[r * (th + GAP):r * (th + GAP) + th, c * (tw + GAP):c * (tw + GAP) + tw] = tile
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(sheet).quantize(256, dither=Image.Dither.NONE).save(out, optimize=True)
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m eval.contact_sheet", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("video", help="an .mp4 or .gif (e.g. from `macmujoco rollout --video`)")
    p.add_argument("out", help="the contact sheet to write (.png)")
    p.add_argument("--frames", type=int, default=9, help="frames in the sheet (default 9)")
    p.add_argument("--cols", type=int, default=3, help="frames per row (default 3)")
    p.add_argument("--tile-width", type=int, default=320, help="width of a frame (px)")
    args = p.parse_args(argv)
    path = contact_sheet(args.video, args.out, frames=args.frames, cols=args.cols,
                         tile_width=args.tile_width)
    print(f"wrote {path} ({path.stat().st_size // 1024} KB)")


if __name__ == "__main__":
    main()
