"""BML blocks on a running engine: composition, interruption and live feedback in BML's XML.

::

    realizer = BMLRealizer(engine)
    realizer.on_feedback(print)               # each message as the standard's XML
    realizer.submit(text, "dialogue.xml")     # diagnostics; ScriptError (nothing changes) if refused
    realizer.interrupt("bml1")                # what runs fades out, what is pending is dropped

Per character, a block's ``composition`` says when it starts: ``MERGE`` (the default) now, beside
what runs; ``APPEND`` when the character's current and pending blocks are predicted to end;
``REPLACE`` now, after interrupting the character's running and pending blocks. BMLA's attributes:
``bmla:interrupt="b1 b2"`` interrupts those blocks first; ``bmla:appendAfter`` (and ``chunkAfter``,
read the same way) starts when those are predicted to end, ``bmla:onStart`` when they start; an
unknown block id is a warning and counts as finished. ``bmla:preplan="true"``: solved and checked
now, started by ``activate(id)`` or a ``<bmla:activate target>``. ``block:behaviour:sync``
references to other blocks use their actual times once reached, else their predicted ones.

Feedback: ``predictionFeedback`` (the block and each behaviour's predicted syncs, engine time) when
a block is accepted or activated, ``blockProgress :start`` when it starts, a ``syncPointProgress``
per sync once, when a frame reaches it (syncs that move nothing — a wait's, an extension's — are
engine markers, :meth:`~embr_kernel.engine.Engine.mark`), ``blockProgress :end`` with ``bmla:status``
``DONE``, or ``INTERRUPTED``: an interrupted behaviour that had begun reports its remaining
``relax`` now and its ``end`` when its fade-out is over, then its block ends.
"""

from __future__ import annotations

import time as clock
from collections.abc import Callable

import attrs
from lxml import etree

from embr_kernel import description as d
from embr_kernel.speech import estimate

from .compile import Attention, Body, attention, compile_block, dynamic, face_change, gaze_point, head_change
from .locomotion import Ground, grounds
from .feedback import _TYPE, _element
from .lexicon import Lexicon, default_lexicon
from .model import BML, BMLA
from .parser import read
from .extensions import ids as _ids
from .targets import BUILT_IN, SceneTargets
from .timing import BlockFailed, schedule

TRACK_STEP = 0.1  # seconds: how often a dynamic gaze looks where its target has gone


@attrs.define(eq=False)
class BlockState:
    id: str
    character: str
    start: float  # engine time: the block's time 0
    end: float  # predicted
    syncs: dict  # feedback id → predicted engine time
    sequences: tuple[int, ...] = ()
    status: str = "PENDING"  # PENDING, IN_EXEC, SUBSIDING (interrupted, fading out), DONE, INTERRUPTED
    ended: set = attrs.field(factory=set)  # sequences that ended
    reported: set = attrs.field(factory=set)  # feedback ids sent
    marks: list = attrs.field(factory=list)  # engine marker handles
    open: set = attrs.field(factory=set)  # marker feedback ids not reached yet

    @property
    def running(self) -> bool:
        return self.status in ("PENDING", "IN_EXEC")


@attrs.frozen
class SpeechAudio:
    """A speech's audio (its planner's bytes: a WAV file) and when it began (engine seconds)."""

    block: str
    speech: str
    start: float
    audio: bytes
    character: str


@attrs.frozen
class Prepared:
    """A block solved and compiled, not started (``bmla:preplan``)."""

    result: object
    script: d.Script
    character: str


class BMLRealizer:
    def __init__(self, engine, lexicon: Lexicon | None = None, fade: float = 0.3, planner=None, targets=None):
        """``planner``: a speech planner's ``plan`` (default: the first the engine's kernel has
        registered, else the text estimate); ``targets``: ``{name: (x, y, z)}`` besides the scene's
        (:mod:`.targets`); ``lexicon``: default the built-in one with the plugins' lexicon files."""
        from .extensions import handlers, lexicon_files
        extensions = engine.kernel.extensions_of("bml")
        self.engine, self.fade = engine, fade
        self.lexicon = lexicon or (Lexicon(lexicon_files(extensions)) if lexicon_files(extensions) else default_lexicon())
        self.elements = handlers(extensions)
        installed = list(engine.kernel.speech_planners.implementations().values())
        self.planner = planner or (installed[0].plan if installed else estimate)
        self.targets = SceneTargets(engine, targets)
        self.blocks: dict[str, BlockState] = {}
        self.prepared: dict[str, Prepared] = {}
        self.compiled: dict[str, d.Script] = {}  # block id → the description it was started as
        self.sent: list[str] = []  # every message, in order (``feedback()``)
        self.audio: list[SpeechAudio] = []  # speeches with audio, as they began
        self._listeners: list[Callable[[str], None]] = []
        self._by_sequence: dict[int, BlockState] = {}
        self._actions: dict[str, tuple] = {}  # start feedback id → (act, behaviour, block id)
        self._results: dict[str, object] = {}  # block id → its Schedule
        self._estimated = False  # the text estimate has been warned about
        #: block id → (its compiled behaviours → when another took their channel, the defaults it began with)
        self._made: dict[str, tuple[dict, object]] = {}
        self._looks: dict[str, object] = {}  # character → its gaze and head defaults (compile.Attention)
        self._tracks: dict[str, tuple] = {}  # dynamic gaze step marker (or its relax) → (state, gaze, default)
        #: character → (block id, when it ends, where it leaves the body): for blocks that follow it
        self._grounds: dict[str, tuple] = {}
        engine.subscribe(self._event)

    def on_feedback(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(xml)`` for every feedback message from now on."""
        self._listeners.append(listener)

    def set_target(self, name: str, position) -> None:
        """A named gaze and pointing target (agent space, metres), for blocks submitted from now."""
        self.targets.set(name, position)

    def submit(self, text: str, source: str = "<bml>") -> list[d.Diagnostic]:
        """Read, solve, compose and schedule every block of ``text``; its diagnostics (each also
        sent as ``warningFeedback``). Raises ``ScriptError`` — and changes nothing — if a block is
        refused."""
        from embr_kernel.errors import ScriptError
        blocks, diagnostics = read(text, source, self.elements)
        ready, grounds_now, looks_now = [], dict(self._grounds), dict(self._looks)
        for block in blocks:
            character = self._character(block)
            offset, notes = self._when(block, character)
            instance = self.engine.instances[character]
            body = Body.of(instance.character, instance.scheduler.scripted)
            previous = grounds_now.get(character)
            if previous and self.engine.time + offset >= previous[1] - 1e-6 and (
                    previous[0] in self.prepared or getattr(self.blocks.get(previous[0]), "running", False) or
                    any(r.block.id == previous[0] for r, _, _ in ready)):
                body = attrs.evolve(body, ground=previous[2])  # after a block still to finish: where it leaves it
            targets = self.targets.table(character)
            try:
                result = schedule(block, self.lexicon, self.planner, self._other_times(self.engine.time + offset),
                                  self.elements, targets, body.ground)
            except BlockFailed as failure:
                raise ScriptError(diagnostics + list(failure.diagnostics)) from None
            looking, compiled = looks_now.get(character, Attention()), {}
            script, problems = compile_block(result, self.lexicon, targets, character, self.elements, body,
                                             tracking=True, looking=looking, compiled=compiled)
            self._made[block.id] = (compiled, looking)
            looks_now[character] = attention(result, targets, looking)[1]
            script = self._performers(script, block, diagnostics)
            _, after = grounds(result, targets, self.lexicon, body.ground, body.leg)
            if after != body.ground:
                ends = max(result.times.values(), default=0.0)
                grounds_now[character] = (block.id, self.engine.time + offset + ends, after)
            diagnostics += list(result.diagnostics) + problems + notes
            ready.append((result, script, character))
        if len(ready) > 1 or any(_preplanned(r.block) for r, _, _ in ready):  # check each before any starts
            for _, script, _ in ready:
                errors = list(self.engine.plan(script).errors)
                if errors:
                    raise ScriptError(diagnostics + errors)
        self._grounds, self._looks = grounds_now, looks_now  # nothing was refused
        for result, script, character in ready:
            if _preplanned(result.block):
                self.prepared[result.block.id] = Prepared(result, script, character)
                self._predict(result, character, self.engine.time, "PENDING")
            else:
                offset, _ = self._when(result.block, character)
                self._launch(result, script, character, offset)
        if self.planner is estimate and not self._estimated and any(
                b.kind == "speech" for r, _, _ in ready for b in r.realized):
            self._estimated = True  # said once: every speech is timed so until a planner is installed
            self._warn("[SPEECH_ESTIMATED] no speech planner is installed: speech is timed by the text estimate "
                       "(word lengths from letters, coarse visemes) and has no audio", source)
        for x in diagnostics:
            self._warn(x.message, x.location)
        return diagnostics

    def activate(self, block_id: str) -> None:
        """Start a preplanned block now (it was solved and checked when it was submitted)."""
        prepared = self.prepared.pop(block_id, None)
        if prepared is not None:
            self._launch(prepared.result, prepared.script, prepared.character, 0.0)

    def interrupt(self, block_id: str) -> None:
        """Stop a block gracefully: its motion fades out over ``fade`` seconds, what has not begun
        is dropped; each behaviour that had begun reports its ``relax`` now and its ``end`` when
        the fade is over; then the block ends ``INTERRUPTED``."""
        self.prepared.pop(block_id, None)
        state = self.blocks.get(block_id)
        if state is None or not state.running:
            return
        engine, now = self.engine, self.engine.time
        engine.stop(state.sequences, self.fade)
        engine.unmark(state.marks)
        state.open.clear()
        begun = {fid.rsplit(":", 1)[0] for fid in state.reported}
        remaining = [(fid, now if fid.endswith(":relax") else now + self.fade) for fid in state.syncs
                     if fid.rsplit(":", 1)[0] in begun and fid not in state.reported and
                     fid.rsplit(":", 1)[1] in ("relax", "end")]
        state.end = now + self.fade if remaining else now
        if state.status == "PENDING" or not remaining:
            self._finish(state, "INTERRUPTED", now)
            return
        state.status = "SUBSIDING"
        for fid, at in remaining:
            state.marks.append(engine.mark(at, (fid,), state.character))
            state.open.add(fid)

    def change_amount(self, b, block_id: str) -> None:
        """``<bmla:parametervaluechange target="block:behaviour" paramId="amount">``: the running
        face behaviour's weights go along the trajectory (from where they are: no jump), then its
        own retraction takes them away; a running head movement's key poses still to come are
        scaled by the amount the trajectory has reached at each."""
        from .extensions import trajectory
        target_block, _, target = (b.attributes.get("target") or "").partition(":")
        state = self.blocks.get(target_block)
        try:
            kind, value, _ = trajectory(b)
            if (b.attributes.get("paramId") or "") != "amount":
                raise LookupError(f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] paramId=\"{b.attributes.get('paramId')}\" of a "
                                  "behaviour: only amount changes a running behaviour")
            if state is None or not state.running or f"{target_block}:{target}:end" not in state.syncs:
                raise LookupError(f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] parametervaluechange '{b.id}': no running "
                                  f"behaviour '{b.attributes.get('target')}'")
            behaviour = self._behaviour_of(target_block, target)
            if behaviour is None or behaviour.kind not in ("faceLexeme", "faceFacs", "faceShift", "head"):
                raise LookupError(f"[CUSTOM_BEHAVIOUR_NOT_SUPPORTED] parametervaluechange '{b.id}': amount changes "
                                  f"a face behaviour or a head movement while it runs (not '{target}')")
        except LookupError as problem:
            self._warn(str(problem), b.location)
            return
        now = self.engine.time
        changed = attrs.evolve(behaviour, attributes={**behaviour.attributes, "amount": str(value)})
        syncs = {s: state.syncs[f"{target_block}:{target}:{s}"] - now for s in behaviour.syncs
                 if f"{target_block}:{target}:{s}" in state.syncs}
        own = self.blocks[block_id].syncs if block_id in self.blocks else {}
        ramp_end = 1e-3 if kind == "instant" else max(own.get(f"{block_id}:{b.id}:end", now) - now, 1e-3)
        if behaviour.kind == "head":
            instance = self.engine.instances[state.character]
            facing = self._made.get(target_block, ({}, Attention()))[1].head
            keys = head_change(behaviour, syncs, ramp_end, value, self.lexicon,
                               Ground.of(instance.character, instance.scheduler.scripted), facing)
        else:
            keys = face_change(changed, syncs, ramp_end, self.lexicon)
        if keys:
            sequence = d.Sequence(state.character, d.Start("relative", 0.0), tuple(
                d.KeyPose(d.TimePoint(round(max(t, 1e-3) * 1000.0, 3), True), c) for t, c in keys))
            first = self.engine.sequences()
            self.engine.submit_description(d.Script((sequence,), source=str(b.location)))
            state.sequences += tuple(range(first, self.engine.sequences()))
            for number in range(first, self.engine.sequences()):
                self._by_sequence[number] = state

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
                    from embr_kernel.errors import ScriptError
                    raise ScriptError(diagnostics + [d.Diagnostic("error", block.location, f"[PARSING_FAILURE] {error}")]
                                      ) from None
            items.append(item)
        return attrs.evolve(script, items=tuple(items))

    def _character(self, block) -> str:
        engine = self.engine
        return engine.instance(block.character).name if block.character else next(iter(engine.instances))

    def _when(self, block, character: str) -> tuple[float, list[d.Diagnostic]]:
        """Seconds from now that the block starts (composition, bmla:appendAfter …), and notes."""
        now, notes = self.engine.time, []
        ends = {i: s.end for i, s in self.blocks.items() if s.running}
        interrupting = set(_ids(block.extensions.get(f"{{{BMLA}}}interrupt")))
        if block.composition == "REPLACE":
            interrupting |= {i for i, s in self.blocks.items() if s.character == character and s.running}
        for i in interrupting & set(ends):
            ends[i] = now + self.fade
        after = _ids(block.extensions.get(f"{{{BMLA}}}appendAfter")) + _ids(block.extensions.get(f"{{{BMLA}}}chunkAfter"))
        starting = _ids(block.extensions.get(f"{{{BMLA}}}onStart"))
        for target in after + starting:
            if target not in self.blocks and target not in self.prepared:
                notes.append(d.Diagnostic("warning", block.location or d.Location(block.source, 1),
                                          f"[CUSTOM_ATTRIBUTE_NOT_SUPPORTED] no block '{target}' is known: "
                                          "counted as finished"))
        waits = [ends[t] for t in after if t in ends]
        waits += [self.blocks[t].start for t in starting if t in self.blocks and self.blocks[t].status == "PENDING"]
        if block.composition == "APPEND":
            waits += [e for i, e in ends.items() if self.blocks[i].character == character]
        return max(waits + [now]) - now, notes

    def _other_times(self, origin: float) -> dict:
        """Every known block's syncs, seconds from ``origin``: actual once reached, else predicted."""
        result = {}
        for state in self.blocks.values():
            times = result.setdefault(state.id, {})
            for fid, predicted in state.syncs.items():
                _, behaviour, sync = fid.split(":", 2)
                times[(behaviour, sync)] = predicted - origin
        return result

    def _launch(self, result, script: d.Script, character: str, offset: float) -> None:
        block, engine = result.block, self.engine
        now = engine.time
        for target in _ids(block.extensions.get(f"{{{BMLA}}}interrupt")):
            self.interrupt(target)
        if block.composition == "REPLACE":
            for state in list(self.blocks.values()):
                if state.character == character and state.running:
                    self.interrupt(state.id)
        if block.id in self.blocks and self.blocks[block.id].running:
            self.interrupt(block.id)  # a block id sent again replaces its earlier block
        old = self.blocks.get(block.id)
        if old is not None and old.status == "SUBSIDING":  # its ids are taken over now: it ends at once
            engine.unmark(old.marks)
            for fid in sorted(old.open, key=lambda f: f.endswith(":end")):  # relax before end
                old.open.discard(fid)
                self._reached(old, fid, now)
        items = tuple(attrs.evolve(item, start=d.Start("relative", item.start.value + offset * 1000.0))
                      if isinstance(item, d.Sequence) else item for item in script.items)
        first = engine.sequences()
        engine.submit_description(attrs.evolve(script, items=items))
        numbers = tuple(range(first, engine.sequences()))
        start = now + offset
        syncs = {f"{block.id}:{b}:{s}": start + t for (b, s), t in sorted(result.times.items(), key=lambda i: i[1])}
        state = BlockState(block.id, character, start, start + max(result.times.values(), default=0.0), syncs, numbers)
        self.blocks[block.id] = state
        for number in numbers:
            self._by_sequence[number] = state
        self._predict(result, character, start, None)
        moving = {c.feedback_id for _, _, c in script.constraints() if c.feedback_id}
        kinds = {b.id: b.kind for b in result.realized}
        compiled, looking = self._made.get(block.id, ({}, Attention()))
        shown = {fid.split(":")[1] for fid in moving} | set(compiled)  # behaviours made (if only in part)
        for fid, at in syncs.items():  # syncs no key pose carries (a wait's, a start …): markers
            behaviour = fid.split(":")[1]
            if fid in moving or not (behaviour in shown or kinds.get(behaviour) == "wait" or
                                     kinds.get(behaviour, "").startswith("{")):
                continue
            state.marks.append(engine.mark(at, (fid,), character))
            state.open.add(fid)
            act = getattr(self.elements.get(kinds[behaviour]), "act", None)
            if act is not None and fid.endswith(":start"):
                self._actions[fid] = (act, result.block.behaviour(behaviour), block.id)
        for b in result.realized:  # dynamic gazes: follow the target from ready to relax, then return
            if dynamic(b) and b.id in compiled:
                ready, relax = syncs[f"{block.id}:{b.id}:ready"], syncs[f"{block.id}:{b.id}:relax"]
                taken = compiled[b.id]  # another gaze takes over from then: it stops following
                until = relax if taken is None else min(relax, start + taken)
                steps = max(int((until - ready) / TRACK_STEP), 0)
                for k in range(steps):  # from each step's time, reached by the next
                    fid = f"{block.id}:{b.id}:~track{k}"
                    self._tracks[fid] = (state, b, None)
                    state.marks.append(engine.mark(ready + k * TRACK_STEP, (fid,), character))
                if taken is None:
                    self._tracks[f"{block.id}:{b.id}:relax"] = (state, b, looking.gaze)
        self._results[block.id] = result
        self.compiled[block.id] = attrs.evolve(script, items=items)
        if not numbers and not state.open:  # nothing to move or wait for: it starts and ends at once
            self._begin(state)
            self._finish(state, "DONE", now)

    def _predict(self, result, character: str, start: float, status: str | None) -> None:
        prediction = _element("predictionFeedback", characterId=character)
        length = max(result.times.values(), default=0.0)
        prediction.append(_element("bml", id=result.block.id, globalStart=start, globalEnd=start + length,
                                   bmla_status=status))
        for b in result.realized:
            namespace, tag = (b.kind[1:].split("}") if b.kind.startswith("{") else (BML, b.kind))
            element = etree.SubElement(prediction, f"{{{namespace}}}{tag}", id=b.id)
            for sync in b.syncs:
                if (b.id, sync) not in result.times:
                    continue
                at = f"{start + result.times[(b.id, sync)]:.4f}"
                if b.kind == "speech" and sync not in ("start", "end"):
                    etree.SubElement(element, f"{{{BML}}}sync", id=sync, globalTime=at)
                else:
                    element.set(sync, at)
        self._send(prediction)

    def _begin(self, state: BlockState) -> None:
        state.status = "IN_EXEC"
        self._send(_element("blockProgress", id=f"{state.id}:start", globalTime=state.start,
                            characterId=state.character, bmla_status="IN_EXEC",
                            bmla_posixTime=int(clock.time() * 1000)))

    def _finish(self, state: BlockState, status: str, at: float) -> None:
        state.status = status
        self._send(_element("blockProgress", id=f"{state.id}:end", globalTime=at, characterId=state.character,
                            bmla_status=status, bmla_posixTime=int(clock.time() * 1000)))

    def _follow(self, fid: str) -> None:
        """A dynamic gaze's next step: a look-at toward where its target is now, reached in a
        :data:`TRACK_STEP` (its relax: back ahead by its end, from wherever it looks)."""
        state, b, back = self._tracks.pop(fid)  # back: at a relax, the gaze default to return to
        if not state.running or state.status == "SUBSIDING":
            return
        now = self.engine.time
        try:
            group, point = gaze_point(b, self.targets.table(state.character))
        except LookupError:
            return  # the target is gone: it keeps looking where it last was
        if fid.endswith(":relax"):  # return, to the gazeShift default or straight ahead
            instance = self.engine.instances[state.character]
            ahead = back or Ground.of(instance.character, instance.scheduler.scripted).point(BUILT_IN["ahead"])
            end = state.syncs.get(f"{state.id}:{b.id}:end", now) - now
            key = d.KeyPose(d.TimePoint(round(max(end, 0.05) * 1000.0, 3), True), (d.LookAtConstraint(group, ahead),))
        else:
            key = d.KeyPose(d.TimePoint(round(TRACK_STEP * 1000.0, 3), True), (d.LookAtConstraint(group, point),))
        first = self.engine.sequences()
        self.engine.submit_description(d.Script((d.Sequence(state.character, d.Start("relative", 0.0), (key,)),),
                                                source=str(b.location)))
        state.sequences += tuple(range(first, self.engine.sequences()))
        for number in range(first, self.engine.sequences()):
            self._by_sequence[number] = state

    def _event(self, event) -> None:
        if event.kind == "mark":
            for fid in event.feedback_ids:
                if fid in self._tracks and not fid.endswith(":relax"):
                    self._follow(fid)
                    continue
                state = self.blocks.get(fid.split(":", 1)[0])
                if state is not None and fid in state.open:
                    state.open.discard(fid)
                    self._reached(state, fid, event.actual)
            return
        state = self._by_sequence.get(event.sequence) if event.sequence is not None else None
        if state is None or not state.running:
            return
        if event.kind == "sequence-start" and state.status == "PENDING":
            self._begin(state)
        elif event.kind == "key":
            for fid in event.feedback_ids:
                if fid.startswith(f"{state.id}:"):
                    self._reached(state, fid, event.actual)
        elif event.kind == "sequence-end":
            state.ended.add(event.sequence)
            self._settle(state, event.actual)

    def _reached(self, state: BlockState, fid: str, at: float) -> None:
        if state.status == "PENDING":
            self._begin(state)
        if fid.endswith(":start") and fid not in state.reported:  # a speech with audio: when it begins
            plan = getattr(self._results.get(state.id), "speech", {}).get(fid.split(":")[1])
            if plan is not None and plan.audio:
                self.audio.append(SpeechAudio(state.id, fid.split(":")[1], at, plan.audio, state.character))
        if fid in self._tracks:  # a dynamic gaze's relax: it returns from here
            self._follow(fid)
        if fid not in state.reported:
            state.reported.add(fid)
            state.syncs[fid] = at  # from now on the actual time (cross-block references)
            self._send(_element("syncPointProgress", id=fid, time=at - state.start, globalTime=at,
                                characterId=state.character))
        action = self._actions.pop(fid, None)
        if action is not None:
            act, behaviour, block_id = action
            act(behaviour, self, block_id)
        self._settle(state, at)

    def _settle(self, state: BlockState, at: float) -> None:
        if state.open:
            return
        if state.status == "SUBSIDING":
            self._finish(state, "INTERRUPTED", at)
        elif state.running and state.ended >= set(state.sequences):
            self._finish(state, "DONE", at)

    def _behaviour_of(self, block_id: str, behaviour_id: str):
        result = self._results.get(block_id)
        return result.block.behaviour(behaviour_id) if result is not None else None

    def _warn(self, message: str, location) -> None:
        found = _TYPE.match(message)
        warning = _element("warningFeedback", id=str(location), type=found.group(1) if found else "WARNING")
        warning.text = _TYPE.sub("", message)
        self._send(warning)

    def outputs(self) -> list[tuple[str, bytes | str]]:
        """A bake's other files: each speech's audio (``.speech-BLOCK-ID.wav``, as its planner made
        it) and ``.speech.json``, when each began (engine seconds) and on whom."""
        if not self.audio:
            return []
        import json
        files = [(f".speech-{a.block}-{a.speech}.wav", a.audio) for a in self.audio]
        listing = [{"file": suffix, "block": a.block, "speech": a.speech, "start": round(a.start, 6),
                    "character": a.character} for (suffix, _), a in zip(files, self.audio)]
        return files + [(".speech.json", json.dumps(listing, indent=1) + "\n")]

    def feedback(self) -> tuple[str, str]:
        """Every message sent so far as one document (``OUT.bmlfeedback.xml`` of a bake)."""
        body = "\n".join(f"  {m}" for m in self.sent)
        return ".bmlfeedback.xml", (f'<?xml version="1.0" encoding="UTF-8"?>\n<feedback xmlns="urn:embr-python:bml:1">'
                                    f"\n{body}\n</feedback>\n")

    def _send(self, element) -> None:
        text = etree.tostring(element, encoding="unicode")
        self.sent.append(text)
        for listener in list(self._listeners):
            listener(text)


def _preplanned(block) -> bool:
    return (block.extensions.get(f"{{{BMLA}}}preplan") or "").lower() == "true"
