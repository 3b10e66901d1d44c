"""BML blocks on a running engine: composition, interruption and live feedback in BML's XML.

::

    realizer = BMLRealizer(engine)
    realizer.on_feedback(print)               # each message as the standard's XML
    realizer.submit(text, "dialogue.xml")     # diagnostics; ScriptError (nothing changes) if refused
    realizer.interrupt("bml1")                # what runs fades out, what is pending is dropped

Per character, a block's ``composition`` says when it starts: ``MERGE`` (the default) now, beside
what runs; ``APPEND`` when the character's current and pending blocks have ended; ``REPLACE`` now,
after interrupting the character's running and pending blocks. BMLA, as AsapRealizer defines it:
``bmla:interrupt="b1 b2"`` interrupts those blocks as this one starts; ``bmla:appendAfter`` starts
it when those have ended; ``bmla:chunkAfter`` when those are subsiding (every behaviour past its
``relax``): a behaviour of theirs on a channel this block uses (an arm, the head, the gaze) ends
there (relax = end) and the two join; ``bmla:onStart`` activates those (preplanned) blocks when
this one starts; ``bmla:preplan="true"``: solved and checked now, started by ``activate(id)`` or a
``<bmla:activate target>``. An unknown block id is a warning naming it. Blocks wait *in the
realizer* and start at the frame their condition is met, so what they follow may end early, late or
be interrupted. ``block:behaviour:sync`` references to other blocks use their actual times once
reached, else their predicted ones.

Feedback is sent at the moment things happen, each with the time of the frame at which it
happened (``globalTime``; ``time`` from the block's start): ``predictionFeedback`` (predicted syncs)
when a block is accepted (``bmla:status="PENDING"`` if it waits) and when it starts;
``blockProgress :start``; a ``syncPointProgress`` per sync, once; ``blockProgress :end`` with
``bmla:status`` ``DONE``, or ``INTERRUPTED``. An interruption reports, at once, the remaining syncs
of every affected behaviour that had begun, then the block's end; the visual fade-out goes on after
it and delays no feedback. Every accepted block ends exactly once. Warnings name the
``block:behaviour`` (or the block) they are about, the source location in their text.
"""

from __future__ import annotations

import collections
import time as clock
from collections.abc import Callable

import attrs
import numpy as np
from lxml import etree

from embr_kernel.contracts.speech import estimate
from embr_kernel.core import description as d
from embr_kernel.core.audio import Sound
from embr_kernel.core.errors import ScriptError, UsageError

from .behaviours.face import face_change
from .behaviours.gaze import attention, dynamic, gaze_point
from .behaviours.head import head_change
from .body import Body
from .compile import channels, compile_block, expressive_syncs
from .context import Attention, CompileContext
from .extensions import handlers, lexicon_files, trajectory
from .extensions import ids as _ids
from .feedback import _TYPE, _element
from .lexicon import Lexicon, default_lexicon
from .locomotion import grounds
from .model import BML, BMLA
from .parser import NO_ID, read
from .targets import SceneTargets
from .timing import BlockFailed, Schedule, schedule

TRACK_STEP = 0.1  # seconds: how often a dynamic gaze looks where its target has gone
FINISHED = ("DONE", "INTERRUPTED")
#: Ended blocks remembered (for other blocks' references to their syncs and ids); older ones are
#: forgotten, so a realizer running for days holds what is running plus this many.
MAX_ENDED_BLOCKS = 1000
#: Feedback messages kept for ``feedback()`` (listeners hear every one): the latest this many.
MAX_MESSAGES = 100_000


@attrs.define(eq=False)
class BlockState:
    """A block the realizer has accepted, from then until it ends."""

    id: str
    character: str
    start: float  # engine time of its time 0: predicted until it begins, then the frame it began
    end: float  # predicted
    syncs: dict  # feedback id → engine time: predicted, the actual one once reached
    result: Schedule  # its solved timing
    script: d.Script  # what it is compiled to, sequences relative to its start
    waits: frozenset = frozenset()  # blocks it starts after (APPEND, bmla:appendAfter)
    chunks: frozenset = frozenset()  # blocks it starts at the subsiding of (bmla:chunkAfter)
    preplanned: bool = False  # waits for an activation (bmla:preplan)
    launched: bool = False  # its motion and markers are on the engine
    status: str = "PENDING"  # PENDING, IN_EXEC, SUBSIDING (every behaviour past its relax), DONE, INTERRUPTED
    sequences: dict = attrs.field(factory=dict)  # engine sequence number → behaviour id ("" if none)
    expected: dict = attrs.field(factory=dict)  # behaviour id → the feedback ids it reports, in time order
    reported: set = attrs.field(factory=set)  # feedback ids sent
    marks: dict = attrs.field(factory=dict)  # engine marker handle → feedback id
    open: set = attrs.field(factory=set)  # marker feedback ids not reached yet
    ended: set = attrs.field(factory=set)  # sequences that ended or were stopped
    cut: set = attrs.field(factory=set)  # behaviours stopped before their end (interrupted, joined)
    interrupted: bool = False  # some behaviour of it was interrupted: it ends INTERRUPTED
    order: int = 0  # accepted (or activated) as the realizer's n-th block
    checked: float | None = None  # engine time its script was last checked against the engine
    tracks: dict = attrs.field(factory=dict)  # a dynamic gaze's step marker (or its relax) → (gaze, default)
    actions: dict = attrs.field(factory=dict)  # start feedback id → (act, behaviour): extensions acting then
    sounds: dict = attrs.field(factory=dict)  # speech id → its voice, playing (Engine.play)
    volumes: dict = attrs.field(factory=dict)  # speech id → (its voice's samples, its volume envelope)

    @property
    def running(self) -> bool:
        """Accepted and not ended (waiting, preplanned or under way)."""
        return self.status not in FINISHED

    def behaviour_of(self, fid: str) -> str:
        return fid.split(":")[1] if fid.count(":") >= 2 else ""

    def settled(self, behaviour: str) -> bool:
        """Past its relax (its end, for behaviours without one), or stopped."""
        fids = self.expected.get(behaviour, [])
        relax = [f for f in fids if f.endswith((":relax", ":end"))]
        return behaviour in self.cut or not fids or (relax[0] if relax else fids[-1]) in self.reported

    def subsides(self) -> float:
        """When every behaviour is predicted to be past its relax (engine time)."""
        times = [self.start]
        for b in self.result.realized:
            at = self.syncs.get(f"{self.id}:{b.id}:relax", self.syncs.get(f"{self.id}:{b.id}:end"))
            if at is not None:
                times.append(at)
        return max(times)


@attrs.frozen
class SpeechAudio:
    """A speech's audio (a WAV file of its planner's samples) and when it began (engine seconds)."""

    block: str
    speech: str
    start: float
    audio: bytes
    character: str


class BMLRealizer:
    def __init__(self, engine, lexicon: Lexicon | None = None, fade: float = 0.3, planner=None, targets=None):
        """``planner``: a speech planner's ``plan`` (default: the kernel's ``speech_planner()``, the
        first installed voice with the lip-sync model, else the text estimate); ``targets``:
        ``{name: (x, y, z)}`` besides the scene's (:mod:`.targets`); ``lexicon``: default the built-in
        one with the plugins' lexicon files; ``fade``: seconds an interrupted behaviour's motion takes to fade out."""
        extensions = engine.kernel.extensions_of("bml")
        self.engine, self.fade = engine, fade
        self.lexicon = lexicon or (
            Lexicon(lexicon_files(extensions)) if lexicon_files(extensions) else default_lexicon()
        )
        self.elements = handlers(extensions)
        self.planner = planner or engine.kernel.speech_planner()
        self.targets = SceneTargets(engine, targets)
        self.blocks: dict[str, BlockState] = {}  # by id: the latest block of each id
        self.compiled: dict[str, d.Script] = {}  # block id → the description it is performed as
        self.sent: collections.deque[str] = collections.deque(maxlen=MAX_MESSAGES)  # messages, in order
        self.audio: list[SpeechAudio] = []  # speeches with audio, as they began
        self._listeners: list[Callable[[str], None]] = []
        self._by_sequence: dict[int, BlockState] = {}
        self._estimated = False  # the text estimate has been warned about
        #: block id → (its compiled behaviours → when another took their channel, the defaults it began with)
        self._made: dict[str, tuple[dict[str, float | None], Attention]] = {}
        self._looks: dict[str, Attention] = {}  # character → its gaze and head defaults
        #: character → (block id, when it ends, where it leaves the body): for blocks that follow it
        self._grounds: dict[str, tuple] = {}
        self._releasing = self._again = False
        self._accepted = 0  # blocks accepted so far
        self._waiting: list[BlockState] = []  # accepted, not launched yet (what _release looks at)
        engine.subscribe(self._event)

    def on_feedback(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(xml)`` for every feedback message from now on."""
        self._listeners.append(listener)

    def set_target(self, name: str, position) -> None:
        """A named gaze and pointing target (agent space, metres), for blocks submitted from now."""
        _text(name, "name")
        self.targets.set(name, position)

    def submit(self, text: str, source: str = "<bml>") -> list[d.Diagnostic]:
        """Read, solve, compose and schedule every block of ``text``; its diagnostics (each also
        sent as ``warningFeedback``). Raises ``ScriptError`` — and changes nothing but sending its
        diagnostics as ``warningFeedback`` — if a block is refused."""
        _text(text, "text")
        _text(source, "source")
        try:
            return self._submit(text, source)
        except ScriptError as refused:
            for x in refused.diagnostics:
                self.warn(x.message, x.location, x.subject)
            raise

    def _submit(self, text: str, source: str) -> list[d.Diagnostic]:
        blocks, diagnostics = read(text, source, self.elements)
        if any(b.id == NO_ID for b in blocks):  # a block nothing could refer to, or report on
            raise ScriptError(diagnostics)
        named = {b.id for b in blocks}
        ready: list[tuple[BlockState, dict[str, float | None], Attention]] = []  # (block, compiled, looking)
        planned: dict[str, BlockState] = {}
        grounds_now, looks_now = dict(self._grounds), dict(self._looks)
        for block in blocks:
            character = self._character(block)
            offset, waits, chunks, notes = self._when(block, character, planned, named)
            body = self._body(character)
            previous = grounds_now.get(character)
            if (
                previous
                and self.engine.time + offset >= previous[1] - 1e-6
                and (getattr(self.blocks.get(previous[0]), "running", False) or previous[0] in planned)
            ):
                body = attrs.evolve(body, ground=previous[2])  # after a block still to finish: where it leaves it
            targets = self.targets.table(character)
            start = self.engine.time + offset
            try:
                result = schedule(
                    block,
                    self.lexicon,
                    self.planner,
                    self._other_times(start, planned),
                    self.elements,
                    targets,
                    body,
                    expressive_syncs,
                )
            except BlockFailed as failure:
                raise ScriptError(diagnostics + list(failure.diagnostics)) from None
            looking = looks_now.get(character, Attention())
            compiled: dict[str, float | None] = {}
            context = CompileContext(
                result, self.lexicon, character, body, targets, self.elements, tracking=True, looking=looking
            )
            script, problems = compile_block(context, compiled)
            looks_now[character] = attention(result, targets, body.eyes, looking)[1]
            script = self._performers(script, block, diagnostics)
            _, after = grounds(result, targets, self.lexicon, body.ground, body.leg)
            length = max(result.times.values(), default=0.0)
            if after != body.ground:
                grounds_now[character] = (block.id, start + length, after)
            diagnostics += list(result.diagnostics) + problems + notes
            syncs = {f"{block.id}:{b}:{s}": start + t for (b, s), t in sorted(result.times.items(), key=lambda i: i[1])}
            state = BlockState(
                block.id,
                character,
                start,
                start + length,
                syncs,
                result,
                script,
                waits,
                chunks,
                _preplanned(block),
                order=self._accepted + len(planned),
            )
            planned[block.id] = state
            ready.append((state, compiled, looking))
        for state, _, _ in ready:  # each checked before anything changes: one that waits cannot be refused later
            errors = list(self.engine.plan(state.script).errors)
            if errors:
                raise ScriptError(diagnostics + [attrs.evolve(x, subject=x.subject or state.id) for x in errors])
            state.checked = self.engine.time
        self._grounds, self._looks = grounds_now, looks_now  # nothing was refused
        self._accepted += len(ready)
        for state, compiled, looking in ready:
            old = self.blocks.get(state.id)
            if old is not None and old.running:
                self.interrupt(state.id)  # a block id sent again replaces its earlier block
            self.blocks[state.id] = state
            self._waiting.append(state)
            self._made[state.id] = (compiled, looking)
            self.compiled[state.id] = state.script
            if state.waits or state.chunks or state.preplanned:
                self._predict(state, "PENDING")
        self._release()
        speaking = next((f"{s.id}:{b.id}" for s, _, _ in ready for b in s.result.realized if b.kind == "speech"), None)
        if getattr(self.planner, "planner", self.planner) is estimate and not self._estimated and speaking:
            self._estimated = True  # said once: every speech is timed so until a planner is installed
            self.warn(
                "[SPEECH_ESTIMATED] no speech planner is installed: speech is timed by the text estimate "
                "(word lengths from letters, coarse visemes) and has no audio",
                source,
                speaking,
            )
        for x in diagnostics:
            self.warn(x.message, x.location, x.subject)
        self._forget()
        return diagnostics

    def _forget(self) -> None:
        """Forget the oldest ended blocks beyond :data:`MAX_ENDED_BLOCKS`."""
        ended = [x for x in self.blocks.values() if not x.running]
        if len(ended) <= MAX_ENDED_BLOCKS:
            return
        ended.sort(key=lambda x: x.order)
        for old in ended[: len(ended) - MAX_ENDED_BLOCKS]:
            del self.blocks[old.id]
            self.compiled.pop(old.id, None)
            self._made.pop(old.id, None)
            for number in old.sequences:
                self._by_sequence.pop(number, None)

    def activate(self, block_id: str) -> None:
        """Start a preplanned block (it was solved and checked when it was submitted): now, or when
        what it waits for (``bmla:appendAfter`` …) is over."""
        _text(block_id, "block_id")
        state = self.blocks.get(block_id)
        if state is not None and state.preplanned and state.running:
            state.preplanned, state.order = False, self._accepted  # from now on as if just accepted
            self._accepted += 1
            self._release()

    def interrupt(self, block_id: str, include=None, exclude=None) -> list[str]:
        """Stop a block, or only its behaviours ``include`` (default: all) less ``exclude``: what
        runs fades out over ``fade`` seconds, what has not begun is dropped, and each stopped
        behaviour that had begun reports its remaining syncs now. A block whose every behaviour is
        stopped ends ``INTERRUPTED`` now; a waiting one ends without starting. Returns the ids in
        ``include``/``exclude`` that the block does not have."""
        _text(block_id, "block_id")
        for name, listed in (("include", include), ("exclude", exclude)):
            if listed is not None and (isinstance(listed, str) or not all(isinstance(i, str) for i in listed)):
                raise UsageError(f"{name} must be a list of behaviour ids (or None), got {listed!r:.80}")
        state = self.blocks.get(block_id)
        if state is None or not state.running:
            return []
        own = [b.id for b in state.result.realized]
        unknown = [i for i in [*(include or ()), *(exclude or ())] if state.result.block.behaviour(i) is None]
        chosen = ((set(include) if include else set(own)) - set(exclude or ())) & set(own)
        now = self.engine.time
        if chosen >= set(own) - state.cut:  # the whole block (an empty one too)
            if state.launched:
                self._stop(state, set(own), now)
            self._finish(state, "INTERRUPTED", now)
            return unknown
        if not chosen - state.cut:  # nothing of it left to stop
            return unknown
        state.interrupted = True
        if not state.launched:  # not begun: it starts without them
            state.script = _without(state.script, state.id, chosen)
            state.cut |= chosen
        else:
            self._stop(state, chosen & set(own), now)
            self._progress(state, now)
        return unknown

    def change_amount(self, b, block_id: str) -> None:
        """``<bmla:parametervaluechange target="block:behaviour" paramId="amount">``: the running
        face behaviour's weights go along the trajectory (from where they are: no jump), then its
        own retraction takes them away; a running head movement's key poses still to come are
        scaled by the amount the trajectory has reached at each."""
        target_block, _, target = (b.attributes.get("target") or "").partition(":")
        state = self.blocks.get(target_block)
        subject = f"{block_id}:{b.id}"
        try:
            kind, value, _ = trajectory(b)
            behaviour = self._behaviour_of(target_block, target)
            if (
                state is None
                or not state.running
                or not state.launched
                or behaviour is None
                or f"{target_block}:{target}:end" not in state.syncs
                or target in state.cut
            ):
                raise LookupError(
                    f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] parametervaluechange '{b.id}': no running "
                    f"behaviour '{b.attributes.get('target')}'"
                )
            name = b.attributes.get("paramId") or ""
            if behaviour.kind == "speech" and name == "volume" and target in state.sounds:
                self._change_volume(state, target, kind, value, b, block_id)
                return
            if behaviour.kind == "speech" and name in ("volume", "rate", "pitch"):
                raise LookupError(
                    f'[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] paramId="{name}" of the running speech '
                    f"'{b.attributes.get('target')}' is not changed: "
                    + (
                        "its timing was planned whole when it started (the voice cannot re-plan the rest)"
                        if name != "volume"
                        else "it has no sound (no voice is installed)"
                    )
                )
            if name != "amount":
                raise LookupError(
                    f'[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] paramId="{name}" of a behaviour: only amount '
                    "changes a running behaviour"
                )
            if behaviour.kind not in ("faceLexeme", "faceFacs", "faceShift", "head"):
                raise LookupError(
                    f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] parametervaluechange '{b.id}': amount changes "
                    f"a face behaviour or a head movement while it runs (not '{target}')"
                )
        except LookupError as problem:
            self.warn(str(problem), b.location, subject)
            return
        now = self.engine.time
        changed = attrs.evolve(behaviour, attributes={**behaviour.attributes, "amount": str(value)})
        syncs = {
            s: state.syncs[f"{target_block}:{target}:{s}"] - now
            for s in behaviour.syncs
            if f"{target_block}:{target}:{s}" in state.syncs
        }
        own = self.blocks[block_id].syncs if block_id in self.blocks else {}
        ramp_end = 1e-3 if kind == "instant" else max(own.get(f"{block_id}:{b.id}:end", now) - now, 1e-3)
        body = self._body(state.character)
        if behaviour.kind == "head":
            facing = self._made.get(target_block, ({}, Attention()))[1].head
            keys = head_change(behaviour, syncs, ramp_end, value, self.lexicon, body, facing)
        else:
            keys = face_change(changed, syncs, ramp_end, self.lexicon, body)
        if keys:
            sequence = d.Sequence(
                state.character,
                d.Start("relative", 0.0),
                tuple(d.KeyPose(d.TimePoint(round(max(t, 1e-3) * 1000.0, 3), True), c) for t, c in keys),
            )
            self._add(state, target, d.Script((sequence,), source=str(b.location)))

    # -- internals ------------------------------------------------------------------------------------
    def _performers(self, script: d.Script, block, diagnostics) -> d.Script:
        """Each sequence's CHARACTER as the scene's instance name (a behaviour may name its own
        performer: a pre-1.0 agent); an unknown one refuses the block."""
        items = []
        for item in script.items:
            if isinstance(item, d.Sequence):
                try:
                    item = attrs.evolve(item, character=self.engine.instance(item.character).name)
                except LookupError as error:
                    raise ScriptError(
                        diagnostics
                        + [d.Diagnostic("error", block.location, f"[PARSING_FAILURE] {error}", subject=block.id)]
                    ) from None
            items.append(item)
        return attrs.evolve(script, items=tuple(items))

    def _body(self, character: str) -> Body:
        """The body of instance ``character``, standing where its scripted pose has it now."""
        instance = self.engine.instances[character]
        return Body.of(instance.character, instance.scheduler.scripted)

    def _character(self, block) -> str:
        if not block.character:
            return next(iter(self.engine.instances))
        try:
            return self.engine.instance(block.character).name
        except LookupError as error:
            raise ScriptError(
                [
                    d.Diagnostic(
                        "error",
                        block.location or d.Location(block.source, 1),
                        f'[PARSING_FAILURE] characterId="{block.character}": {error}',
                        subject=block.id,
                    )
                ]
            ) from None

    def _when(self, block, character: str, planned: dict, named: set):
        """When the block is predicted to start (seconds from now); the blocks it waits to end and
        to subside; notes. ``planned``: the blocks of this submission before it."""
        now, notes = self.engine.time, []
        known = {i: s for i, s in self.blocks.items() if s.running}
        known.update(planned)
        interrupting = set(_ids(block.extensions.get(f"{{{BMLA}}}interrupt"))) | {block.id}
        if block.composition == "REPLACE":
            interrupting |= {i for i, s in known.items() if s.character == character and not s.preplanned}
        after = _ids(block.extensions.get(f"{{{BMLA}}}appendAfter"))
        chunk = _ids(block.extensions.get(f"{{{BMLA}}}chunkAfter"))
        for name, meaning in (
            ("appendAfter", "counted as ended"),
            ("chunkAfter", "counted as ended"),
            ("onStart", "nothing to activate"),
            ("interrupt", "nothing to interrupt"),
        ):
            for target in _ids(block.extensions.get(f"{{{BMLA}}}{name}")):
                if (
                    target in planned
                    or (target in self.blocks and target != block.id)
                    or (name == "onStart" and target in named)
                ):
                    continue  # onStart may name a block later in the same submission: it is known when this starts
                why = (
                    f"block '{target}' comes later in this submission"
                    if target in named
                    else f"no block '{target}' is known"
                )
                notes.append(
                    d.Diagnostic(
                        "warning",
                        block.location or d.Location(block.source, 1),
                        f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] bmla:{name}: {why}: {meaning}",
                        subject=block.id,
                    )
                )
        waits = {t for t in after if t in known} - interrupting
        chunks = {t for t in chunk if t in known} - interrupting
        if block.composition == "APPEND":
            waits |= {i for i, s in known.items() if s.character == character and not s.preplanned} - interrupting
        times = [known[t].end for t in waits] + [known[t].subsides() for t in chunks]
        return max(times + [now]) - now, frozenset(waits), frozenset(chunks), notes

    def _other_times(self, origin: float, planned: dict) -> dict:
        """Every known block's syncs (and those of ``planned``, earlier in this submission), seconds
        from ``origin``: actual once reached, else predicted."""
        result: dict[str, dict[tuple[str, str], float]] = {}
        for state in [*self.blocks.values(), *planned.values()]:
            times = result.setdefault(state.id, {})
            for fid, predicted in state.syncs.items():
                _, behaviour, sync = fid.split(":", 2)
                times[(behaviour, sync)] = predicted - origin
        return result

    def _release(self) -> None:
        """Launch every waiting block whose condition is met (now, at this frame)."""
        if self._releasing:
            self._again = True
            return
        self._releasing = True
        try:
            self._again = True
            while self._again:
                self._again = False
                self._waiting = [s for s in self._waiting if s.running and not s.launched]
                for state in sorted(self._waiting, key=lambda s: s.order):
                    if (
                        state.status == "PENDING"
                        and not state.launched
                        and not state.preplanned
                        and all(self._over(w) for w in state.waits)
                        and all(self._over(c) or self.blocks[c].status == "SUBSIDING" for c in state.chunks)
                    ):
                        self._launch(state)
        finally:
            self._releasing = False

    def _over(self, block_id: str) -> bool:
        state = self.blocks.get(block_id)
        return state is None or not state.running

    def _launch(self, state: BlockState) -> None:
        block, engine = state.result.block, self.engine
        now = engine.time
        if state.checked != now:  # it waited: the scene may have changed since it was checked
            errors = list(engine.plan(state.script).errors)
            if errors:
                for x in errors:
                    self.warn(x.message, x.location, x.subject or state.id)
                self._finish(state, "INTERRUPTED", now)
                return
        state.launched = True
        for target in _ids(block.extensions.get(f"{{{BMLA}}}interrupt")):
            if getattr(self.blocks.get(target), "order", state.order) < state.order:  # accepted before it
                self.interrupt(target)
        if block.composition == "REPLACE":
            for other in list(self.blocks.values()):  # what was accepted (or activated) before it
                if (
                    other.order < state.order
                    and other.character == state.character
                    and other.running
                    and not other.preplanned
                ):
                    self.interrupt(other.id)
        for target in state.chunks:
            self._join(self.blocks.get(target), state)
        shift = now - state.start
        state.start, state.end = now, state.end + shift
        state.syncs = {fid: at + shift for fid, at in state.syncs.items()}
        self._add(state, None, state.script)
        self._predict(state, None)
        result, character = state.result, state.character
        moving = {c.feedback_id for _, _, c in state.script.constraints() if c.feedback_id}
        kinds = {b.id: b.kind for b in result.realized}
        compiled, looking = self._made.get(block.id, ({}, Attention()))
        shown = {state.behaviour_of(fid) for fid in moving} | set(compiled)  # behaviours made (if only in part)
        for fid, at in state.syncs.items():  # in time order
            behaviour = state.behaviour_of(fid)
            if behaviour in state.cut:
                continue
            if fid not in moving:  # a sync no key pose carries (a wait's, a start …): a marker
                if not (
                    behaviour in shown or kinds.get(behaviour) == "wait" or kinds.get(behaviour, "").startswith("{")
                ):
                    continue
                self._mark(state, at, fid)
            state.expected.setdefault(behaviour, []).append(fid)
            act = getattr(self.elements.get(kinds.get(behaviour, "")), "act", None)
            if act is not None and fid.endswith(":start"):
                state.actions[fid] = (act, result.block.behaviour(behaviour))
        for b in result.realized:  # dynamic gazes: follow the target from ready to relax, then return
            if dynamic(b) and b.id in compiled and b.id not in state.cut:
                ready, relax = state.syncs[f"{block.id}:{b.id}:ready"], state.syncs[f"{block.id}:{b.id}:relax"]
                taken = compiled[b.id]  # another gaze takes over from then: it stops following
                until = relax if taken is None else min(relax, now + taken)
                for k in range(max(int((until - ready) / TRACK_STEP), 0)):  # from each step's time, reached by the next
                    fid = f"{block.id}:{b.id}:~track{k}"
                    state.tracks[fid] = (b, None)
                    state.marks[engine.mark(ready + k * TRACK_STEP, (fid,), character)] = fid
                if taken is None:
                    state.tracks[f"{block.id}:{b.id}:relax"] = (b, looking.gaze)
        state.marks[engine.mark(now, (f"{block.id}:~start",), character)] = f"{block.id}:~start"

    def _mark(self, state: BlockState, at: float, fid: str) -> None:
        state.marks[self.engine.mark(at, (fid,), state.character)] = fid
        state.open.add(fid)

    def _add(self, state: BlockState, behaviour: str | None, script: d.Script) -> None:
        """Motion of a block on the engine: its own (``behaviour`` None: each sequence belongs to the
        behaviour its feedback ids name), or more for one behaviour (a changed amount, a gaze's next look)."""
        first = self.engine.sequences()
        self.engine.submit_description(script)
        numbers = range(first, self.engine.sequences())
        owners = {
            e.sequence: state.behaviour_of(e.feedback_ids[0])
            for e in self.engine.scheduled()
            if e.kind == "key" and e.feedback_ids and e.sequence in numbers
        }
        for number in numbers:
            state.sequences[number] = behaviour if behaviour is not None else owners.get(number, "")
            self._by_sequence[number] = state

    def _stop(self, state: BlockState, behaviours: set, now: float) -> None:
        """Stop these behaviours of a launched block now: their motion fades out, their markers are
        dropped, and those that had begun report their remaining syncs at once."""
        numbers = [
            n
            for n, owner in state.sequences.items()
            if n not in state.ended
            and (owner in behaviours or (owner == "" and behaviours >= {b.id for b in state.result.realized}))
        ]
        state.ended |= set(numbers)
        self.engine.stop(numbers, self.fade)
        for behaviour in behaviours & state.sounds.keys():  # its voice stops too (a short fade)
            self.engine.play(attrs.evolve(state.sounds.pop(behaviour), cut=now))
        handles = [h for h, fid in state.marks.items() if state.behaviour_of(fid) in behaviours]
        self.engine.unmark(handles)
        for handle in handles:
            state.open.discard(state.marks.pop(handle))
        for b, fids in state.expected.items():
            if b in behaviours and b not in state.cut and any(f in state.reported for f in fids):
                for fid in fids:
                    self._report(state, fid, now)
        state.cut |= behaviours
        for table in (state.tracks, state.actions):
            for fid in [f for f in table if state.behaviour_of(f) in behaviours]:
                del table[fid]

    def _change_volume(self, state: BlockState, target: str, kind: str, value: float, b, block_id: str) -> None:
        """A running speech's volume along the trajectory from now (percent of its voice's own,
        0 to 200): its sound from here on scaled, ramping (``linear``, over the change's own start
        to end) or at once (``instant``); what was heard already stays."""
        if not 0.0 <= value <= 200.0:
            message = f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] volume {value:g} of '{b.id}': 0 to 200 (percent) is expected"
            self.warn(message, b.location, f"{block_id}:{b.id}")
            return
        value /= 100.0
        sound, now = state.sounds[target], self.engine.time
        own = self.blocks[block_id].syncs if block_id in self.blocks else {}
        ramp = 0.0 if kind == "instant" else max(own.get(f"{block_id}:{b.id}:end", now) - now, 0.0)
        original, ts, gs = state.volumes.get(target, (sound.samples, [now], [1.0]))
        here = float(np.interp(now, ts, gs))  # the envelope so far, then from here to the new value
        ts, gs = (
            [t for t in ts if t < now] + [now, now + max(ramp, 1.0 / sound.rate)],
            [g for t, g in zip(ts, gs, strict=True) if t < now] + [here, value],
        )
        gain = np.interp(sound.start + np.arange(len(original)) / sound.rate, ts, gs)
        louder = np.clip(np.round(original * gain), -32768, 32767).astype(np.int16)
        state.volumes[target] = (original, ts, gs)
        state.sounds[target] = self.engine.play(attrs.evolve(sound, samples=louder))

    def _join(self, previous: BlockState | None, state: BlockState) -> None:
        """``bmla:chunkAfter``: where a subsiding behaviour of ``previous`` is on a channel this block
        uses (the same character's arm, head or gaze), its retraction is cut — it ends now, at its
        relax — and the new behaviour goes on from there."""
        if previous is None or not previous.running or not previous.launched:
            return
        mine = {channel for sequence in state.script.sequences for channel in _channels(state, sequence)}
        taken = {
            _owner(sequence)
            for sequence in previous.script.sequences
            if _owner(sequence) not in previous.cut and _channels(previous, sequence) & mine
        }
        if taken - {""}:
            self._stop(previous, taken - {""}, self.engine.time)
            self._progress(previous, self.engine.time)

    def _predict(self, state: BlockState, status: str | None) -> None:
        prediction = _element("predictionFeedback", characterId=state.character)
        result, start = state.result, state.start
        prediction.append(_element("bml", id=state.id, globalStart=start, globalEnd=state.end, bmla_status=status))
        for b in result.realized:
            if b.id in state.cut:
                continue
            namespace, tag = b.kind[1:].split("}") if b.kind.startswith("{") else (BML, b.kind)
            element = etree.SubElement(prediction, f"{{{namespace}}}{tag}", id=b.id)
            for sync in b.syncs:
                at = state.syncs.get(f"{state.id}:{b.id}:{sync}")
                if at is None:
                    continue
                if b.kind == "speech" and sync not in ("start", "end"):
                    etree.SubElement(element, f"{{{BML}}}sync", id=sync, globalTime=f"{at:.4f}")
                else:
                    element.set(sync, f"{at:.4f}")
        self._send(prediction)

    def _begin(self, state: BlockState, at: float) -> None:
        state.status, state.start = "IN_EXEC", at
        self._send(
            _element(
                "blockProgress",
                id=f"{state.id}:start",
                globalTime=at,
                characterId=state.character,
                bmla_status="IN_EXEC",
                bmla_posixTime=int(clock.time() * 1000),
            )
        )
        if state.running:  # (a listener may have interrupted it)
            for target in _ids(state.result.block.extensions.get(f"{{{BMLA}}}onStart")):
                self.activate(target)

    def _finish(self, state: BlockState, status: str, at: float) -> None:
        if not state.running:
            return
        state.status = status
        self.engine.unmark(list(state.marks))
        state.marks.clear()
        state.open.clear()
        state.tracks.clear()
        state.actions.clear()
        self._send(
            _element(
                "blockProgress",
                id=f"{state.id}:end",
                globalTime=at,
                characterId=state.character,
                bmla_status=status,
                bmla_posixTime=int(clock.time() * 1000),
            )
        )
        self._release()

    def _progress(self, state: BlockState, at: float) -> None:
        """After something of a launched block happened: does it subside, does it end?"""
        if not state.running or not state.launched:
            return
        done = not state.open and state.ended >= set(state.sequences)
        if state.status == "PENDING":  # stopped from outside before its first frame: it ends unbegun
            if done and state.interrupted:
                self._finish(state, "INTERRUPTED", at)
            return
        if state.status == "IN_EXEC" and all(state.settled(b) for b in state.expected):
            state.status = "SUBSIDING"
            self._release()
        if done and state.running:
            self._finish(state, "INTERRUPTED" if state.interrupted else "DONE", at)

    def _follow(self, state: BlockState, fid: str) -> None:
        """A dynamic gaze's next step: a look-at toward where its target is now, reached in a
        :data:`TRACK_STEP` (its relax: back ahead by its end, from wherever it looks)."""
        b, back = state.tracks.pop(fid)  # back: at a relax, the gaze default to return to
        if not state.running or b.id in state.cut:
            return
        now = self.engine.time
        try:
            group, point = gaze_point(
                b, self.targets.table(state.character), Body.of(self.engine.instances[state.character].character).eyes
            )
        except LookupError:
            return  # the target is gone: it keeps looking where it last was
        if fid.endswith(":relax"):  # return, to the gazeShift default or straight ahead
            body = self._body(state.character)
            ahead = back or body.ground.point(body.ahead)
            end = state.syncs.get(f"{state.id}:{b.id}:end", now) - now
            key = d.KeyPose(d.TimePoint(round(max(end, 0.05) * 1000.0, 3), True), (d.LookAtConstraint(group, ahead),))
        else:
            key = d.KeyPose(d.TimePoint(round(TRACK_STEP * 1000.0, 3), True), (d.LookAtConstraint(group, point),))
        self._add(
            state,
            b.id,
            d.Script((d.Sequence(state.character, d.Start("relative", 0.0), (key,)),), source=str(b.location)),
        )

    def _event(self, event) -> None:
        if event.kind == "mark":
            for fid in event.feedback_ids:
                state = self.blocks.get(fid.split(":", 1)[0])
                if state is None:
                    continue
                if fid in state.tracks and not fid.endswith(":relax"):
                    self._follow(state, fid)
                elif fid == f"{state.id}:~start":  # the frame its time 0 is reached
                    if state.status == "PENDING" and state.launched:
                        self._begin(state, event.actual)
                        self._progress(state, event.actual)
                elif fid in state.open:
                    state.open.discard(fid)
                    self._reached(state, fid, event.actual)
            return
        state = self._by_sequence.get(event.sequence) if event.sequence is not None else None
        if state is None or not state.running:
            return
        if event.kind == "sequence-start" and state.status == "PENDING":
            self._begin(state, event.actual)
        elif event.kind == "key":
            for fid in event.feedback_ids:
                if fid.startswith(f"{state.id}:"):
                    self._reached(state, fid, event.actual)
        elif event.kind == "sequence-end":
            state.ended.add(event.sequence)
            self._progress(state, event.actual)
        elif event.kind in ("interrupted", "cancelled") and event.sequence not in state.ended:
            self._lost(state, event.sequence, event.actual)

    def _lost(self, state: BlockState, number: int, at: float) -> None:
        """A sequence stopped by someone else (``Engine.stop``, a TIME_RESET): once all of a
        behaviour's are, it is interrupted, as by :meth:`interrupt`."""
        state.ended.add(number)
        behaviour = state.sequences.get(number, "")
        if all(n in state.ended for n, b in state.sequences.items() if b == behaviour):
            state.interrupted = True
            self._stop(state, {behaviour} if behaviour else {b.id for b in state.result.realized}, at)
        self._progress(state, at)

    def _reached(self, state: BlockState, fid: str, at: float) -> None:
        if state.status == "PENDING":
            self._begin(state, at)
        if state.behaviour_of(fid) in state.cut or not state.running:
            return
        if fid.endswith(":start") and fid not in state.reported:  # a speech with audio: when it begins
            behaviour = state.behaviour_of(fid)
            plan = getattr(state.result, "speech", {}).get(behaviour)
            if plan is not None and plan.audio is not None:
                self.audio.append(SpeechAudio(state.id, behaviour, at, plan.wav(), state.character))
                begins = state.start + state.result.time(behaviour, "start")  # to the sample, not the frame
                voice = Sound(plan.audio, plan.sample_rate, begins, state.character, f"{state.id}:{behaviour}")
                state.sounds[behaviour] = self.engine.play(voice)
        if fid in state.tracks:  # a dynamic gaze's relax: it returns from here
            self._follow(state, fid)
        self._report(state, fid, at)
        action = state.actions.pop(fid, None)
        if action is not None:
            act, behaviour = action
            act(behaviour, self, state.id)
        self._progress(state, at)

    def _report(self, state: BlockState, fid: str, at: float) -> None:
        """A ``syncPointProgress``, once per sync; from then on its time is the actual one."""
        if fid in state.reported:
            return
        state.reported.add(fid)
        state.syncs[fid] = at
        self._send(
            _element("syncPointProgress", id=fid, time=at - state.start, globalTime=at, characterId=state.character)
        )

    def _behaviour_of(self, block_id: str, behaviour_id: str):
        state = self.blocks.get(block_id)
        return state.result.block.behaviour(behaviour_id) if state is not None else None

    def warn(self, message: str, location, subject: str = "") -> None:
        """A ``warningFeedback`` about ``subject`` (``block:behaviour``, a block id; else the
        location), the location leading its text."""
        found = _TYPE.match(message)
        warning = _element("warningFeedback", id=subject or str(location), type=found.group(1) if found else "WARNING")
        warning.text = f"{location}: {_TYPE.sub('', message)}" if location else _TYPE.sub("", message)
        self._send(warning)

    def outputs(self) -> list[tuple[str, bytes | str]]:
        """A bake's other files: each speech's audio (``.speech-BLOCK-ID.wav``, as its planner made
        it) and ``.speech.json``, when each began (engine seconds) and on whom."""
        if not self.audio:
            return []
        import json

        files = [(f".speech-{a.block}-{a.speech}.wav", a.audio) for a in self.audio]
        listing = [
            {"file": suffix, "block": a.block, "speech": a.speech, "start": round(a.start, 6), "character": a.character}
            for (suffix, _), a in zip(files, self.audio, strict=True)
        ]
        return files + [(".speech.json", json.dumps(listing, indent=1) + "\n")]

    def feedback(self) -> tuple[str, str]:
        """Every message sent so far as one document (``OUT.bmlfeedback.xml`` of a bake)."""
        body = "\n".join(f"  {m}" for m in self.sent)
        return ".bmlfeedback.xml", (
            f'<?xml version="1.0" encoding="UTF-8"?>\n<feedback xmlns="urn:embr-python:bml:1">\n{body}\n</feedback>\n'
        )

    def _send(self, element) -> None:
        text = etree.tostring(element, encoding="unicode")
        self.sent.append(text)
        for listener in list(self._listeners):
            listener(text)


def _text(value, what: str) -> None:
    if not isinstance(value, str):
        raise UsageError(f"{what} must be a string, got {type(value).__name__} {value!r:.80}")


def _preplanned(block) -> bool:
    return (block.extensions.get(f"{{{BMLA}}}preplan") or "").lower() == "true"


def _owner(sequence: d.Sequence) -> str:
    """The behaviour a compiled sequence belongs to (by its feedback ids), "" if it carries none."""
    for element in sequence.elements:
        for c in getattr(element, "constraints", ()):
            if c.feedback_id and c.feedback_id.count(":") >= 2:
                return c.feedback_id.split(":")[1]
    return ""


def _channels(state: BlockState, sequence: d.Sequence) -> set[tuple[str, str]]:
    """(character, channel) pairs a compiled sequence of ``state`` drives (an arm, the head, the gaze)."""
    behaviour = state.result.block.behaviour(_owner(sequence))
    if behaviour is None:
        return set()
    constraints = [c for element in sequence.elements for c in getattr(element, "constraints", ())]
    return {(sequence.character, channel) for channel in channels(behaviour.kind, constraints)}


def _without(script: d.Script, block_id: str, behaviours: set) -> d.Script:
    """``script`` less the sequences of ``behaviours``."""
    return attrs.evolve(
        script, items=tuple(i for i in script.items if not (isinstance(i, d.Sequence) and _owner(i) in behaviours))
    )
