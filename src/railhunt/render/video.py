"""Video files (mp4, GIF) and a progress bar on stderr.

Both formats go through mediapy with the ffmpeg binary that the pip package
``imageio-ffmpeg`` ships (no system ffmpeg needed): mp4 as H.264 (yuv420p,
so width and height must be even), GIF with one palette for the whole clip
(ffmpeg ``palettegen``/``paletteuse``). Frames are streamed to ffmpeg, never
held in memory. The file is written under a temporary name beside the target
and renamed at the end (:func:`railhunt.io.atomic_path`): a failed or
interrupted render leaves no partial file.

Read mp4 files back with ``imageio_ffmpeg.read_frames``: ``mediapy.read_video``
1.2.7 passes ``-vsync``, which the ffmpeg of imageio-ffmpeg 0.8.2 rejects.
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path
from typing import Iterator

from ..errors import RailhuntError
from ..io import atomic_path

__all__ = ["VIDEO_SUFFIXES", "video_writer", "Progress", "ffmpeg_exe"]

VIDEO_SUFFIXES = (".mp4", ".gif")


def ffmpeg_exe() -> str:
    """Path of the ffmpeg binary of imageio-ffmpeg."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as exc:  # pragma: no cover - a dependency
        raise RailhuntError(f"no ffmpeg for writing videos ({exc}); pip install imageio-ffmpeg") from None


@contextlib.contextmanager
def video_writer(out, width: int, height: int, fps: float) -> Iterator:
    """Context manager yielding ``add(frame)``; the file appears at ``out`` on success only."""
    import mediapy

    suffix = Path(out).suffix.lower()
    mediapy.set_ffmpeg(ffmpeg_exe())
    codec = "gif" if suffix == ".gif" else "h264"
    with atomic_path(out) as tmp:
        with mediapy.VideoWriter(tmp, shape=(int(height), int(width)), fps=float(fps), codec=codec) as w:
            yield w.add_image


class Progress:
    """A one-line progress bar on stderr (``\\r``-updated on a terminal, every 10 % otherwise)."""

    def __init__(self, total: int, label: str = "rendering", enabled: bool = True, stream=None):
        self.total, self.label, self.enabled = max(int(total), 1), label, enabled
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last = -1

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        frac = done / self.total
        step = int(frac * (100 if self.tty else 10))
        if step == self._last and done < self.total:
            return
        self._last = step
        el = time.perf_counter() - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else 0.0
        n = 24
        bar = "#" * int(frac * n) + "." * (n - int(frac * n))
        line = f"{self.label} [{bar}] {done}/{self.total} frames, {rate:4.1f} frames/s, {eta:4.0f} s left"
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
