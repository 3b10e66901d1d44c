"""Writing rendered frames: MP4 (through imageio-ffmpeg, whose wheel ships
ffmpeg), GIF (Pillow), a folder of PNGs, or one PNG. A video, GIF or PNG is written to a
temporary file beside its target and renamed when complete (:func:`embr_kernel.assets.files.replacing`),
so a failed render leaves no half-written file."""

from __future__ import annotations

import tempfile
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from embr_kernel.assets import files
from embr_kernel.core.errors import EmbrError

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
    """``add`` frames of one size ((H, W, 3) uint8), then ``close``. A video gets ``audio`` (a WAV
    file's bytes) as its sound track (AAC); the other kinds have no sound."""

    def __init__(self, path: str | Path, size: tuple[int, int], fps: float, audio: bytes | None = None):
        self.path, self.size, self.fps = Path(path), size, fps
        self.kind = kind_of(path)
        self.count = 0
        self._gif: list = []
        self._ffmpeg = None
        self._files = ExitStack()  # the temporary file, renamed over the target on close
        self._target = self.path
        if self.kind == "video":
            if size[0] % 2 or size[1] % 2:
                raise EmbrError(f"video size {size[0]}x{size[1]}: width and height must be even")
            try:
                import imageio_ffmpeg
            except ImportError:
                raise EmbrError("writing video needs imageio-ffmpeg: pip install imageio-ffmpeg") from None
        if self.kind == "frames":
            files.check_output(self.path, folder=True)
            self.path.mkdir(exist_ok=True)
            return
        self._target = self._files.enter_context(files.replacing(self.path))
        if self.kind == "video":
            try:
                sound = None
                if audio:
                    folder = Path(self._files.enter_context(tempfile.TemporaryDirectory(prefix="embr-audio-")))
                    sound = folder / "audio.wav"
                    sound.write_bytes(audio)
                self._ffmpeg = imageio_ffmpeg.write_frames(
                    str(self._target),
                    size,
                    fps=fps,
                    codec="libx264",
                    pix_fmt_out="yuv420p",
                    quality=8,
                    macro_block_size=1,
                    output_params=["-movflags", "+faststart"],
                    audio_path=str(sound) if sound else None,
                    audio_codec="aac" if sound else None,
                    ffmpeg_log_level="error",  # not its guess of a mono layout
                )
                self._ffmpeg.send(None)
            except BaseException as error:
                self.__exit__(type(error), error, error.__traceback__)
                raise

    def add(self, frame: np.ndarray) -> None:
        from PIL import Image

        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.shape != (self.size[1], self.size[0], 3):
            raise ValueError(f"frame of shape {frame.shape}, expected {(self.size[1], self.size[0], 3)}")
        if self.kind == "video":
            if self._ffmpeg is None:
                raise EmbrError(f"{self.path}: a frame added after the video was closed")
            self._ffmpeg.send(frame.tobytes())
        elif self.kind == "gif":
            self._gif.append(Image.fromarray(frame))
        elif self.kind == "frames":
            Image.fromarray(frame).save(self.path / f"frame_{self.count:05d}.png")
        elif self.count == 0:
            Image.fromarray(frame).save(self._target, format="PNG")
        self.count += 1

    def close(self) -> None:
        """Finish the file and put it in place."""
        if self._ffmpeg is not None:
            self._ffmpeg.close()
            self._ffmpeg = None
        if self._gif:
            self._gif[0].save(
                self._target,
                format="GIF",
                save_all=True,
                append_images=self._gif[1:],
                loop=0,
                duration=max(20, int(round(1000 / self.fps))),
                optimize=False,
            )
            self._gif = []
        self._files.close()

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is None:
            self.close()
            return
        if self._ffmpeg is not None:  # a failure half-way: nothing is put in place
            try:
                self._ffmpeg.close()
            except Exception:  # ffmpeg's own complaint; the original error is the one to report
                pass
            self._ffmpeg = None
        self._gif = []
        self._files.__exit__(*exc)  # removes the temporary file; the error goes on
