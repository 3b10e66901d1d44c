"""libespeak-ng through ctypes, and the process it runs in.

:class:`Espeak` is the binding: loaded and initialised once per process (the library hangs a second
``espeak_Initialize`` after ``espeak_Terminate``), one call at a time (it keeps global state: the
current voice, its parameters, the synth callback). Its synthesizer also carries state from one
utterance to the next (the glottal source's phase and flutter, the echo buffer), so the same text
gives different samples, and even lengths, after different histories. :class:`VoiceProcess` makes
every synthesis start from the same state: the library runs in a helper process that initialises
it and never speaks itself; each synthesis runs in a child forked from it, which answers and exits.
The library comes from the ``espeakng-loader`` wheel (with its ``espeak-ng-data``), else from the
system's ``libespeak-ng.so.1``.
"""

from __future__ import annotations

import atexit
import ctypes
import ctypes.util
import os
import pickle
import struct
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import attrs
import numpy as np

SYNCHRONOUS = 2  # AUDIO_OUTPUT_SYNCHRONOUS: the callback gets the audio, nothing is played
PHONEME_EVENTS, PHONEME_IPA, DONT_EXIT = 0x0001, 0x0002, 0x8000
CHARS_UTF8, SSML = 0x01, 0x10
POS_CHARACTER = 1
RATE, VOLUME, PITCH = 1, 2, 3  # espeak_PARAMETER
WORD, MARK, END, PHONEME, LIST_TERMINATED = 1, 3, 5, 7, 0  # espeak_EVENT_TYPE
EE_OK, EE_NOT_FOUND = 0, 2
GENDERS = {1: "male", 2: "female"}


class _Id(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _Id),
    ]


class _Voice(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("languages", ctypes.c_void_p),  # (priority byte, NUL-terminated tag)*, then a 0 byte
        ("identifier", ctypes.c_char_p),
        ("gender", ctypes.c_ubyte),
        ("age", ctypes.c_ubyte),
        ("variant", ctypes.c_ubyte),
        ("xx1", ctypes.c_ubyte),
        ("score", ctypes.c_int),
        ("spare", ctypes.c_void_p),
    ]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event))


@attrs.frozen
class Event:
    """One synthesis event: ``kind`` WORD, MARK, PHONEME or END; ``position`` 1-based in the input
    text (markup counted), ``ms`` into the audio; ``value`` the word number, mark name or phoneme."""

    kind: int
    position: int
    length: int
    ms: int
    value: int | str


@attrs.frozen
class VoiceEntry:
    identifier: str  # the file under espeak-ng-data/voices, e.g. "gmw/en-US"
    name: str
    languages: tuple[tuple[int, str], ...]  # (priority, tag): a lower priority is preferred
    gender: int


class Espeak:
    """The binding, in the process (and thread) that calls it; loaded on first use."""

    def __init__(self) -> None:
        self._lib: ctypes.CDLL | None = None
        self.sample_rate = 0
        self.data: Path | None = None
        self._audio: list[np.ndarray] = []
        self._events: list[Event] = []
        self._callback = _CALLBACK(self._receive)  # kept: the library holds a pointer to it

    def _call(self, method, *args):
        """``method(*args)``, the library loaded first."""
        if self._lib is None:
            self._load()
        return method(*args)

    def _load(self) -> None:
        path, data = _library_files()
        lib = ctypes.CDLL(path)
        lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
        lib.espeak_Synth.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int, ctypes.c_uint]
        lib.espeak_Synth.argtypes += [ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
        lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
        lib.espeak_SetParameter.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.espeak_ListVoices.restype = ctypes.POINTER(ctypes.POINTER(_Voice))
        lib.espeak_ListVoices.argtypes = [ctypes.c_void_p]
        lib.espeak_Info.restype = ctypes.c_char_p
        lib.espeak_Info.argtypes = [ctypes.POINTER(ctypes.c_char_p)]
        rate = lib.espeak_Initialize(SYNCHRONOUS, 0, data, PHONEME_EVENTS | PHONEME_IPA | DONT_EXIT)
        if rate <= 0:
            raise OSError(f"espeak-ng could not start (espeak_Initialize gave {rate}; data: {data!r})")
        lib.espeak_SetSynthCallback(self._callback)
        found = ctypes.c_char_p()
        lib.espeak_Info(ctypes.byref(found))
        self._lib, self.sample_rate = lib, rate
        self.data = Path(found.value.decode()) if found.value else None

    def _loaded(self) -> ctypes.CDLL:
        assert self._lib is not None
        return self._lib

    def sample_rate_loaded(self) -> int:
        return self._call(lambda: self.sample_rate)

    def version(self) -> str:
        return self._call(lambda: self._loaded().espeak_Info(None).decode())

    def voices(self) -> tuple[VoiceEntry, ...]:
        return self._call(self._list)

    def _list(self) -> tuple[VoiceEntry, ...]:
        assert self._lib is not None
        found, entries = self._lib.espeak_ListVoices(None), []
        for i in range(100_000):
            if not found[i]:
                break
            v = found[i].contents
            entries.append(VoiceEntry(v.identifier.decode(), v.name.decode(), _languages(v.languages), int(v.gender)))
        return tuple(entries)

    def variants(self) -> tuple[str, ...]:
        """The voice variants (``espeak-ng-data/voices/!v``), e.g. ``f3``, ``klatt``."""
        self._call(lambda: None)  # loaded: the data folder is known
        folder = self.data / "voices" / "!v" if self.data else None
        return tuple(sorted(p.name for p in folder.iterdir() if p.is_file())) if folder and folder.is_dir() else ()

    def synthesize(self, ssml: str, voice: str, rate: int, pitch: int, volume: int) -> tuple[np.ndarray, list[Event]]:
        """Mono int16 samples and the events of speaking ``ssml`` with ``voice`` (a name espeak takes,
        ``identifier`` or ``identifier+variant``); raises LookupError if espeak does not find it."""
        return self._call(self._synthesize, ssml, voice, rate, pitch, volume)

    def preload(self, voice: str) -> None:
        """Load ``voice`` (its data read, its pages touched) without speaking: a synthesis after it
        gives the same samples as without it."""
        self._call(lambda: self._lib.espeak_SetVoiceByName(voice.encode()) if self._lib else None)

    def _synthesize(self, ssml: str, voice: str, rate: int, pitch: int, volume: int):
        lib = self._lib
        assert lib is not None
        if lib.espeak_SetVoiceByName(voice.encode()) != EE_OK:
            raise LookupError(voice)
        for parameter, value in ((RATE, rate), (PITCH, pitch), (VOLUME, volume)):
            lib.espeak_SetParameter(parameter, value, 0)
        self._audio, self._events = [], []
        text = ssml.encode() + b"\0"
        code = lib.espeak_Synth(text, len(text), 0, POS_CHARACTER, 0, CHARS_UTF8 | SSML, None, None)
        lib.espeak_Synchronize()
        if code != EE_OK:
            raise OSError(f"espeak_Synth gave {code}")
        audio = np.concatenate(self._audio) if self._audio else np.zeros(0, np.int16)
        return audio, self._events

    def _receive(self, wav, count, events) -> int:
        if wav and count > 0:
            self._audio.append(np.ctypeslib.as_array(wav, shape=(count,)).astype(np.int16))
        i = 0
        while events[i].type != LIST_TERMINATED:
            e = events[i]
            if e.type in (WORD, MARK, END, PHONEME):
                value: int | str = e.id.number
                if e.type == PHONEME:
                    value = e.id.string.decode("utf-8", "replace")
                elif e.type == MARK:
                    value = e.id.name.decode("utf-8", "replace") if e.id.name else ""
                self._events.append(Event(e.type, e.text_position, e.length, e.audio_position, value))
            i += 1
        return 0


def _languages(address: int | None) -> tuple[tuple[int, str], ...]:
    if not address:
        return ()
    raw, found, k = ctypes.string_at(address, 1024), [], 0
    while k < len(raw) and raw[k] != 0:
        end = raw.index(b"\0", k + 1)
        found.append((raw[k], raw[k + 1 : end].decode("utf-8", "replace")))
        k = end + 1
    return tuple(found)


def _library_files() -> tuple[str, bytes | None]:
    """The library to load and its data folder: the wheel's, else the system's (its own data)."""
    try:
        import espeakng_loader

        return espeakng_loader.get_library_path(), espeakng_loader.get_data_path().encode()
    except ImportError:
        pass
    system = ctypes.util.find_library("espeak-ng") or "libespeak-ng.so.1"
    return system, None


_SHARED: VoiceProcess | None = None
_SHARED_LOCK = threading.Lock()


def shared() -> VoiceProcess:
    """The program's one :class:`VoiceProcess` (started on first use)."""
    global _SHARED
    with _SHARED_LOCK:
        if _SHARED is None:
            _SHARED = VoiceProcess()
        return _SHARED


class VoiceProcess:
    """espeak-ng in a helper process (``python -m embr_speech_espeak.server``), each synthesis in
    a child forked from its pristine state: the same request always gives the same samples.
    Thread-safe (one request at a time); started on first use, ended with the program."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._process: subprocess.Popen | None = None
        self._hello: dict = {}

    @property
    def sample_rate(self) -> int:
        return self._started()["sample_rate"]

    def version(self) -> str:
        return self._started()["version"]

    def voices(self) -> tuple[VoiceEntry, ...]:
        return self._started()["voices"]

    def variants(self) -> tuple[str, ...]:
        return self._started()["variants"]

    def synthesize(self, ssml: str, voice: str, rate: int, pitch: int, volume: int) -> tuple[np.ndarray, list[Event]]:
        """As :meth:`Espeak.synthesize`, from the library's state after initialisation."""
        kind, value = self._ask(("synthesize", (ssml, voice, rate, pitch, volume)))
        if kind == "LookupError":
            raise LookupError(value)
        if kind != "ok":
            raise OSError(f"espeak-ng: {value}")
        audio, events = value
        return np.frombuffer(audio, dtype=np.int16), events

    def close(self) -> None:
        with self._lock:
            process, self._process = self._process, None
            if process is not None:
                process.stdin.close()  # type: ignore[union-attr]
                try:
                    process.wait(timeout=2)
                except subprocess.TimeoutExpired:
                    process.kill()

    def _started(self) -> dict:
        with self._lock:
            if self._process is None or self._process.poll() is not None:
                self._start()
            return self._hello

    def _start(self) -> None:
        env = os.environ | {"PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        self._process = subprocess.Popen(
            [sys.executable, "-m", "embr_speech_espeak.server"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        kind, value = self._exchange(None)
        if kind != "ok":
            self._process = None
            raise OSError(f"espeak-ng could not start: {value}")
        self._hello = value
        atexit.register(self.close)

    def _ask(self, message) -> tuple[str, Any]:
        with self._lock:
            if self._process is None or self._process.poll() is not None:
                self._start()
            return self._exchange(message)

    def _exchange(self, message) -> tuple[str, Any]:
        process = self._process
        assert process is not None and process.stdin is not None and process.stdout is not None
        try:
            if message is not None:
                send(process.stdin, message)
            answer = receive(process.stdout)
        except OSError as error:
            answer = None
            reason = str(error)
        else:
            reason = "it ended"
        if answer is None:  # the process is gone: started again on the next request
            process.kill()
            self._process = None
            return "OSError", f"the voice process failed ({reason})"
        return answer


def send(stream, message) -> None:
    send_pickled(stream, pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL))


def send_pickled(stream, data: bytes) -> None:
    """A message already pickled (the voice process passes its children's answers on as they are)."""
    stream.write(struct.pack("<Q", len(data)) + data)
    stream.flush()


def receive(stream):
    """The next message, or None at the end of the stream."""
    head = stream.read(8)
    if len(head) < 8:
        return None
    (length,) = struct.unpack("<Q", head)
    data = stream.read(length)
    return pickle.loads(data) if len(data) == length else None
