"""Headless rendering: offscreen renderer, frame overlays, MP4/GIF video writer.

* :class:`OffscreenRenderer` (``renderer.py``): ``uint8`` RGB frames of any MjModel/MjData
  from a named or free camera, one reused OpenGL context.
* :func:`draw_overlay`, :func:`agent_labels`, :func:`progress_bar` (``overlay.py``):
  per-agent macro-action labels, tick/return line, extra lines, progress bars;
  :func:`paste_inset`: a second view in a corner.
* :class:`VideoWriter` (``video.py``): MP4 (H.264) or GIF by file extension.
* :func:`measure_render_fps` (``bench.py``): render + overlay + encode throughput.
"""

from macmujoco.render.bench import measure_render_cost, measure_render_fps
from macmujoco.render.overlay import (
    AgentLabel,
    agent_labels,
    draw_overlay,
    draw_text,
    paste_inset,
    progress_bar,
)
from macmujoco.render.renderer import (
    OffscreenRenderer,
    camera_names,
    check_size,
    parse_size,
    resolve_camera,
)
from macmujoco.render.video import FORMATS, VideoWriter, check_video_path, write_video

__all__ = [
    "FORMATS",
    "AgentLabel",
    "OffscreenRenderer",
    "VideoWriter",
    "agent_labels",
    "camera_names",
    "check_size",
    "check_video_path",
    "draw_overlay",
    "draw_text",
    "measure_render_cost",
    "measure_render_fps",
    "paste_inset",
    "parse_size",
    "progress_bar",
    "resolve_camera",
    "write_video",
]
