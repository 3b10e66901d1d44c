"""Live sound: an engine's sounds played on an output device as its time passes, and a clock that
follows the stream, so a live run's frames keep to what is heard.

The stream (sounddevice, the ``[playback]`` extra, or any backend with its interface) pulls blocks
from :meth:`Speaker.fill`; stream frame 0 is the engine's time when the speaker was opened, and a
sound starts at the frame of its start. Sounds are those the engine plays (:meth:`Engine.play`):
a later one of a name replaces the earlier from where the stream is (a cut speech fades out, a
new volume takes over). :func:`open_speaker` says in one line why there is no sound where it
cannot open one (no sounddevice, no PortAudio, no output device) and the run goes on silent.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from embr_kernel.core.audio import Sound
from embr_kernel.output.soundtrack import FULL_SCALE, at_rate

RATE = 44_100  # the stream's samples a second
BLOCK = 256  # frames a callback fills (about 6 ms: a live speech waits at most that for its stream)

#: ``backend(rate, block, callback) -> stream``: a started stream calling ``callback(out, frames,
#: time, status)`` with ``out`` an int16 array of shape (frames, 1) to fill; ``stream.latency`` (s)
#: and ``stream.close()``.
Backend = Callable[[int, int, Callable], object]


class Speaker:
    """Plays ``engine``'s sounds from now on through a stream of ``backend``."""

    def __init__(self, engine, backend: Backend, rate: int = RATE, block: int = BLOCK):
        from scipy.signal import resample_poly  # noqa: F401 - now (0.5-0.8 s), not at the first sound

        self.rate, self.origin = rate, engine.time
        self._lock = threading.Lock()
        self._sounds: dict[str, tuple[Sound, np.ndarray]] = {}  # by name: the sound, at the stream's rate
        self._frames = 0  # handed to the stream so far
        self._filled_at = time.perf_counter()
        for sound in engine.sounds():
            self._add(sound)
        self._unsubscribe = engine.subscribe(self._hear)
        try:
            self.stream = backend(rate, block, self.fill)
        except BaseException:
            self._unsubscribe()
            raise

    def _hear(self, event) -> None:
        if event.kind == "sound" and event.sound is not None:
            self._add(event.sound)

    def _add(self, sound: Sound) -> None:
        samples = at_rate(sound, self.rate)
        with self._lock:
            self._sounds[sound.name or f"~{id(sound)}"] = (sound, samples)

    def fill(self, out: np.ndarray, frames: int, _time=None, _status=None) -> None:
        """The stream's next ``frames``: every sound's samples over them, summed, clipped at full scale."""
        with self._lock:
            first, total, heard = self._frames, np.zeros(frames), []
            for name, (sound, samples) in self._sounds.items():
                begin = int(round((sound.start - self.origin) * self.rate))
                lo, hi = max(first, begin), min(first + frames, begin + len(samples))
                if hi > lo:
                    total[lo - first : hi - first] += samples[lo - begin : hi - begin]
                elif begin + len(samples) <= first:
                    heard.append(name)  # over: forgotten
            for name in heard:
                del self._sounds[name]
            self._frames += frames
            self._filled_at = time.perf_counter()
        out[:, 0] = np.clip(np.round(total), -FULL_SCALE - 1, FULL_SCALE).astype(np.int16)

    def clock(self) -> float:
        """Seconds of the stream heard so far (less its latency), between two callbacks as time goes:
        a live run's clock while sound plays."""
        with self._lock:
            frames, at = self._frames, self._filled_at
        latency = float(getattr(self.stream, "latency", 0.0) or 0.0)
        since = min(time.perf_counter() - at, BLOCK / self.rate)
        return max(0.0, frames / self.rate + since - latency)

    def close(self) -> None:
        self._unsubscribe()
        close = getattr(self.stream, "close", None)
        if close is not None:
            close()


def sounddevice_backend(rate: int, block: int, callback: Callable) -> object:
    """An output stream on the default device (sounddevice, on PortAudio), started."""
    import sounddevice

    stream = sounddevice.OutputStream(samplerate=rate, blocksize=block, channels=1, dtype="int16", callback=callback)
    stream.start()
    return stream


def open_speaker(engine, backend: Backend | None = None, notice: Callable[[str], None] = print) -> Speaker | None:
    """A :class:`Speaker` on ``engine`` (``backend``: sounddevice's default output), or None with one
    ``notice`` line (``audio playback off: <reason>``) where no sound can be played."""
    try:
        return Speaker(engine, backend or sounddevice_backend)
    except ImportError:
        reason = "sounddevice is not installed (pip install 'embr-kernel[playback]')"
    except Exception as error:  # no PortAudio (OSError), no device (sounddevice.PortAudioError), …
        reason = (str(error).splitlines() or [type(error).__name__])[0]
    notice(f"audio playback off: {reason}")
    return None
