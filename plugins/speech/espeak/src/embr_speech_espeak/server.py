"""The voice process (``python -m embr_speech_espeak.server``, started by ``VoiceProcess``).

It loads and initialises espeak-ng, says hello (sample rate, version, voices, variants), then
answers each request read from stdin on its own stdout: a synthesis runs in a child forked for it,
so this process's library never speaks and every synthesis starts from the same state. Whatever
the library prints goes to stderr. It ends when its stdin does.
"""

from __future__ import annotations

import os
import pickle

from .library import Espeak, receive, send


def _in_child(espeak: Espeak, args: tuple) -> tuple[str, object]:
    if not hasattr(os, "fork"):  # no fork here: in this process (the state then carries over)
        return _synthesize(espeak, args)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: answer, then exit without any of the parent's clean-up
        os.close(read)
        try:
            with os.fdopen(write, "wb") as out:
                out.write(pickle.dumps(_synthesize(espeak, args), protocol=pickle.HIGHEST_PROTOCOL))
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as answer:
        data = answer.read()
    os.waitpid(pid, 0)
    return pickle.loads(data) if data else ("OSError", "the synthesis ended without an answer")


def _synthesize(espeak: Espeak, args: tuple) -> tuple[str, object]:
    try:
        audio, events = espeak.synthesize(*args)
    except LookupError as error:
        return "LookupError", str(error)
    except Exception as error:  # noqa: BLE001 - reported to the program, which says it in one line
        return "OSError", f"{type(error).__name__}: {error}"
    return "ok", (audio.tobytes(), events)


def main() -> None:
    requests = os.fdopen(os.dup(0), "rb")
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # the library's own printing goes to stderr, never into the answers
    espeak = Espeak()
    try:
        hello = {
            "sample_rate": espeak.sample_rate_loaded(),
            "version": espeak.version(),
            "voices": espeak.voices(),
            "variants": espeak.variants(),
        }
    except Exception as error:  # noqa: BLE001
        send(answers, ("OSError", f"{type(error).__name__}: {error}"))
        return
    send(answers, ("ok", hello))
    while (message := receive(requests)) is not None:
        operation, args = message
        send(answers, _in_child(espeak, args) if operation == "synthesize" else ("OSError", f"no {operation}"))


if __name__ == "__main__":
    main()
