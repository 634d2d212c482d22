"""A figure's frames written as a ``.gif`` (Pillow) or an ``.mp4`` (FFmpeg from
imageio-ffmpeg), drawing only what moves.

Matplotlib's ``FuncAnimation.save`` redraws the whole figure for every frame (axes,
ticks, labels, every obstacle), three times over with its Pillow writer: a 200-frame
team animation took 46 s, almost all of it text layout of tick labels that never
change. Here the still parts are drawn once, their pixels kept, and each frame puts
them back and draws the moving artists over them (matplotlib's blitting, done to an
off-screen Agg canvas). The moving artists are drawn above everything still.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def write_movie(
    path: Path,
    figure: Any,
    moving: Sequence[Any],
    update: Callable[[int], object],
    frames: int,
    fps: int,
    dpi: int,
) -> None:
    """Write ``frames`` frames of ``figure`` to ``path`` (its suffix picks the format):
    frame ``i`` is the figure after ``update(i)``, which may change only ``moving``
    (artists of the figure or its axes)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figure.set_dpi(dpi)
    canvas = FigureCanvasAgg(figure)
    for artist in moving:
        artist.set_animated(True)  # left out of the figure's own draw: the still part
    canvas.draw()
    still = canvas.copy_from_bbox(figure.bbox)

    def frame(i: int) -> np.ndarray:
        update(i)
        canvas.restore_region(still)
        for artist in moving:
            holder = artist.axes if artist.axes is not None else figure
            holder.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba()).copy()

    if path.suffix.lower() == ".gif":
        _write_gif(path, (frame(i) for i in range(frames)), fps)
    else:
        _write_mp4(path, (frame(i) for i in range(frames)), fps)


def _write_gif(path: Path, rgba_frames: Any, fps: int) -> None:
    from PIL import Image

    # each frame is converted as it comes (a palette image is a quarter of RGBA)
    images = (Image.fromarray(f, "RGBA").convert("RGB") for f in rgba_frames)
    first = next(images)
    first.save(
        path, format="GIF", save_all=True, append_images=images, duration=1000 // fps, loop=0
    )


def _write_mp4(path: Path, rgba_frames: Any, fps: int) -> None:
    import imageio_ffmpeg  # type: ignore[import-untyped]

    writer = None
    try:
        for f in rgba_frames:
            # yuv420p needs even sides: drop an odd last row or column
            f = f[: f.shape[0] // 2 * 2, : f.shape[1] // 2 * 2]
            if writer is None:
                writer = imageio_ffmpeg.write_frames(
                    str(path),
                    (f.shape[1], f.shape[0]),
                    pix_fmt_in="rgba",
                    fps=fps,
                    codec="libx264",
                    output_params=["-pix_fmt", "yuv420p", "-f", "mp4"],
                    macro_block_size=1,
                )
                writer.send(None)
            writer.send(np.ascontiguousarray(f))
    finally:
        if writer is not None:
            writer.close()
