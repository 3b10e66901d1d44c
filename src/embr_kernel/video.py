"""Writing rendered frames: MP4 (through imageio-ffmpeg, whose wheel ships
ffmpeg), GIF (Pillow), a folder of PNGs, or one PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import EmbrError

VIDEO_SUFFIXES = (".mp4", ".mov", ".mkv", ".webm")


def kind_of(path: str | Path) -> str:
    """``video``, ``gif``, ``png`` or ``frames`` (a folder), from the path."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        return "video"
    if suffix in (".gif", ".png"):
        return suffix[1:]
    if suffix == "" or path.is_dir() or str(path).endswith("/"):
        return "frames"
    raise EmbrError(f"{path}: cannot tell what to write from '{suffix}'; use .mp4, .gif, .png or a folder/")


class FrameWriter:
    """``add`` frames of one size ((H, W, 3) uint8), then ``close``."""

    def __init__(self, path: str | Path, size: tuple[int, int], fps: float):
        self.path, self.size, self.fps = Path(path), size, fps
        self.kind = kind_of(path)
        self.count = 0
        self._gif: list = []
        self._ffmpeg = None
        if self.kind == "video":
            if size[0] % 2 or size[1] % 2:
                raise EmbrError(f"video size {size[0]}x{size[1]}: width and height must be even")
            try:
                import imageio_ffmpeg
            except ImportError:
                raise EmbrError("writing video needs imageio-ffmpeg: pip install imageio-ffmpeg") from None
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._ffmpeg = imageio_ffmpeg.write_frames(str(self.path), size, fps=fps, codec="libx264",
                                                       pix_fmt_out="yuv420p", quality=8, macro_block_size=1,
                                                       output_params=["-movflags", "+faststart"])
            self._ffmpeg.send(None)
        elif self.kind == "frames":
            self.path.mkdir(parents=True, exist_ok=True)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)

    def add(self, frame: np.ndarray) -> None:
        from PIL import Image
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.shape != (self.size[1], self.size[0], 3):
            raise ValueError(f"frame of shape {frame.shape}, expected {(self.size[1], self.size[0], 3)}")
        if self.kind == "video":
            self._ffmpeg.send(frame.tobytes())
        elif self.kind == "gif":
            self._gif.append(Image.fromarray(frame))
        elif self.kind == "frames":
            Image.fromarray(frame).save(self.path / f"frame_{self.count:05d}.png")
        elif self.count == 0:
            Image.fromarray(frame).save(self.path)
        self.count += 1

    def close(self) -> None:
        if self._ffmpeg is not None:
            self._ffmpeg.close()
            self._ffmpeg = None
        if self._gif:
            self._gif[0].save(self.path, save_all=True, append_images=self._gif[1:], loop=0,
                              duration=max(20, int(round(1000 / self.fps))), optimize=False)
            self._gif = []

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
