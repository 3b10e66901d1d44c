"""The voice process (``python -m embr_speech_espeak.server``, started by ``VoiceProcess``).

It loads and initialises espeak-ng, says hello (sample rate, version, voices, variants), then
answers each request read from stdin on its own stdout. A synthesis runs in a child forked for
it, so this process's library never speaks and every synthesis starts from the same state. The
child is forked, and loads the default voice, while the process waits for the request it will
answer (a *spare*): neither the fork nor the voice's loading nor the child's exit is paid between
a request and its answer, which is passed on as the child pickled it. (Loading a voice leaves the
samples as they were; saying a warm-up utterance would not: the synthesizer carries state.)
Whatever the library prints goes to stderr. It ends
when its stdin does, and so does a spare that was never asked.
"""

from __future__ import annotations

import os
import pickle

from .library import Espeak, receive, send, send_pickled

#: The voice a spare loads while it waits (the one most requests name).
PRELOADED = "en"


class Spare:
    """A child forked, its voice loaded, ahead of the request it will answer (once)."""

    def __init__(self, espeak: Espeak, inherited: tuple[int, ...]):
        ask_read, self._ask = os.pipe()
        self._answer, answer_write = os.pipe()
        self.pid = os.fork()
        if self.pid == 0:  # the child: load a voice, answer one request, exit without the parent's clean-up
            try:
                for fd in (*inherited, self._ask, self._answer):
                    os.close(fd)  # the client sees the process end when the parent does
                espeak.preload(PRELOADED)
                with os.fdopen(ask_read, "rb") as ask, os.fdopen(answer_write, "wb") as out:
                    request = ask.read()
                    if request:
                        out.write(pickle.dumps(_synthesize(espeak, pickle.loads(request)), pickle.HIGHEST_PROTOCOL))
            finally:
                os._exit(0)
        os.close(ask_read)
        os.close(answer_write)

    def answer(self, args: tuple) -> bytes:
        """The answer to ``args``, pickled as the child wrote it (it is then left to :meth:`reap`)."""
        with os.fdopen(self._ask, "wb") as ask:
            ask.write(pickle.dumps(args, protocol=pickle.HIGHEST_PROTOCOL))
        with os.fdopen(self._answer, "rb") as answer:
            data = answer.read()
        return data or pickle.dumps(("OSError", "the synthesis ended without an answer"))

    def reap(self) -> None:
        """Wait for the answered child to be gone (its exit is not the program's wait)."""
        os.waitpid(self.pid, 0)

    def close(self) -> None:
        """Let it go unasked: it sees the end of its request and exits."""
        os.close(self._ask)
        os.close(self._answer)
        os.waitpid(self.pid, 0)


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
    inherited = (0, requests.fileno(), answers.fileno())
    # no fork here (Windows): in this process (the synthesizer's state then carries over)
    spare = Spare(espeak, inherited) if hasattr(os, "fork") else None
    while (message := receive(requests)) is not None:
        operation, args = message
        if operation != "synthesize":
            send(answers, ("OSError", f"no {operation}"))
        elif spare is None:
            send(answers, _synthesize(espeak, args))
        else:
            send_pickled(answers, spare.answer(args))
            spare.reap()
            spare = Spare(espeak, inherited)  # the next one, while the program takes this answer
    if spare is not None:
        spare.close()


if __name__ == "__main__":
    main()
