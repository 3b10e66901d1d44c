"""The project's own BML realizer conformance suite: the scenarios realizer test suites of the SAIBA
community run (core BML 1.0 and AsapRealizer's BMLA), written for this project, each asserting the
feedback the way a conformance harness does — sync times within 0.1 s *and* within one frame, each
behaviour's syncs in order and once, the exact lists of block starts and ends, and the warnings.

With a voice installed no scenario without a real problem gets any warning; without one, a
scenario with speech gets exactly one ``SPEECH_ESTIMATED`` notice besides."""

import importlib.util

import pytest
from lxml import etree

from embr_kernel.core.errors import ScriptError

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

FPS = 30
FRAME = 1 / FPS + 1e-4  # one frame, and the 4 decimals the feedback is written with
TOLERANCE = min(0.1, FRAME)  # the conformance suites' 0.1 s, and one frame
BMLA_STATUS = "{http://www.asap-project.org/bmla}status"
NS = (
    'xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmla="http://www.asap-project.org/bmla" '
    'xmlns:bmlt="http://hmi.ewi.utwente.nl/bmlt"'
)
GESTURE = ("start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end")
FACE = ("start", "attackPeak", "relax", "end")
GAZE = ("start", "ready", "relax", "end")
SPAN = ("start", "end")


class Harness:
    """One realizer on the default character (autonomous behaviours off), its feedback parsed."""

    def __init__(self, *others: str):
        """``others``: more instances of the default character beside Amber, one metre apart."""
        from embr_kernel import Config, Kernel
        from embr_kernel.core.placement import Placement
        from embr_kernel.engine import Engine, InstanceSpec

        off = [
            (f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")
        ]
        scene = [InstanceSpec("Amber", "default")] + [
            InstanceSpec(name, "default", (), Placement((1.0 + k, 0.0, 0.0), 0.0)) for k, name in enumerate(others)
        ]
        self.engine = Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)), scene)
        self.realizer = bml.BMLRealizer(self.engine)
        self.messages: list = []
        self.realizer.on_feedback(lambda text: self.messages.append(etree.fromstring(text)))
        self.frame = 0

    def perform(self, text: str, source: str = "<bml>"):
        return self.realizer.submit(text if "xmlns=" in text else text.replace("<bml", f"<bml {NS}", 1), source)

    def run(self, until: float | None = None) -> None:
        """Frames up to engine time ``until`` (default: until nothing is scheduled for 0.3 s)."""
        idle = 0
        while True:
            t = self.frame / FPS
            if until is not None and t > until + 1e-9:
                return
            self.engine.advance(t)
            self.frame += 1
            idle = idle + 1 if self.engine.busy_until() <= t + 1e-9 else 0
            if until is None and idle > 0.3 * FPS:
                return

    # -- what was sent ----------------------------------------------------------------------------------
    def of(self, kind: str) -> list:
        return [m for m in self.messages if etree.QName(m).localname == kind]

    def sync_list(self) -> list[tuple[str, float]]:
        return [(m.get("id"), float(m.get("globalTime"))) for m in self.of("syncPointProgress")]

    def sync(self, block: str, behaviour: str, sync: str) -> float:
        found = [t for fid, t in self.sync_list() if fid == f"{block}:{behaviour}:{sync}"]
        assert len(found) == 1, f"{block}:{behaviour}:{sync} reported {len(found)} times"
        return found[0]

    def relative(self, block: str, behaviour: str, sync: str) -> float:
        (m,) = [m for m in self.of("syncPointProgress") if m.get("id") == f"{block}:{behaviour}:{sync}"]
        return float(m.get("time"))

    def starts(self) -> list[str]:
        return [m.get("id")[:-6] for m in self.of("blockProgress") if m.get("id").endswith(":start")]

    def ends(self) -> list[str]:
        return [m.get("id")[:-4] for m in self.of("blockProgress") if m.get("id").endswith(":end")]

    def block(self, block: str, what: str) -> tuple[float, str]:
        (m,) = [m for m in self.of("blockProgress") if m.get("id") == f"{block}:{what}"]
        return float(m.get("globalTime")), m.get(BMLA_STATUS)

    def warnings(self) -> list[tuple[str, str]]:
        return [(m.get("id"), m.get("type")) for m in self.of("warningFeedback")]

    # -- what a conformance harness asserts -------------------------------------------------------------
    def assert_syncs_in_order(self, block: str, behaviour: str, names) -> None:
        reported = [
            (fid.rsplit(":", 1)[1], t) for fid, t in self.sync_list() if fid.startswith(f"{block}:{behaviour}:")
        ]
        assert [name for name, _ in reported] == list(names), f"{block}:{behaviour}: {reported}"
        times = [t for _, t in reported]
        assert times == sorted(times), f"{block}:{behaviour}: {reported}"

    def assert_no_duplicates(self) -> None:
        ids = [fid for fid, _ in self.sync_list()]
        assert len(ids) == len(set(ids)), "a sync reported twice"
        for kind in ("starts", "ends"):
            listed = getattr(self, kind)()
            assert len(listed) == len(set(listed)), f"a block {kind[:-1]}s twice: {listed}"

    def assert_block_starts_and_ends(self, *blocks, ended_only=()) -> None:
        """Exactly these blocks started and ended (each start before its end), ``ended_only`` ended
        without starting (dropped before they began)."""
        assert sorted(self.starts()) == sorted(blocks)
        assert sorted(self.ends()) == sorted([*blocks, *ended_only])
        for b in blocks:
            assert self.block(b, "start")[0] <= self.block(b, "end")[0] + 1e-9
            order = [m.get("id") for m in self.of("blockProgress")]
            assert order.index(f"{b}:start") < order.index(f"{b}:end")

    def assert_linked(self, a: float, b: float) -> None:
        assert abs(a - b) <= TOLERANCE, f"{a:.4f} and {b:.4f} are not linked (±{TOLERANCE:.4f} s)"

    def assert_after(self, later: str, earlier: str) -> None:
        """Block ``later`` started when ``earlier`` ended (within a frame), not before, and after it
        in the feedback."""
        start, end = self.block(later, "start")[0], self.block(earlier, "end")[0]
        assert end - 1e-9 <= start <= end + TOLERANCE, f"{later} starts at {start:.4f}, {earlier} ends at {end:.4f}"
        order = [m.get("id") for m in self.of("blockProgress")]
        assert order.index(f"{earlier}:end") < order.index(f"{later}:start")

    def assert_one_behaviour(self, behaviour: str, names, start: float | None = None, end: float | None = None) -> None:
        """A one-block scenario (block ``bml1``): the behaviour's syncs in order, at its relative start
        and end; the block started and ended; no warnings, nothing twice."""
        self.assert_syncs_in_order("bml1", behaviour, names)
        for sync, at in (("start", start), ("end", end)):
            if at is not None:
                self.assert_linked(self.relative("bml1", behaviour, sync), at)
        self.assert_block_starts_and_ends("bml1")
        self.assert_warnings()
        self.assert_no_duplicates()

    def assert_warnings(self, *expected) -> None:
        """The warnings, as (id, type) pairs, besides the one text-estimate notice of speech."""
        got = [w for w in self.warnings() if w[1] != "SPEECH_ESTIMATED"]
        assert sorted(got) == sorted(expected), got
        assert len([w for w in self.warnings() if w[1] == "SPEECH_ESTIMATED"]) <= 1


@pytest.fixture
def h():
    return Harness()


SPEECH = '<speech id="speech1"><text>Welcome to the lab, it is good to see you here today.</text></speech>'
LONG_SPEECH = (
    '<speech id="speech1"><text>This is a long explanation of what we are going to do here today, '
    'step by <sync id="s1"/> step, so listen carefully to every word of it please.</text></speech>'
)


def test_an_empty_block_starts_and_ends_at_once(h):
    h.perform('<bml id="bml1"/>')
    h.run()
    h.assert_block_starts_and_ends("bml1")
    assert h.block("bml1", "start")[0] == h.block("bml1", "end")[0] and h.block("bml1", "end")[1] == "DONE"
    h.assert_warnings()
    h.assert_no_duplicates()


def test_a_block_without_an_id_is_refused_with_one_located_warning(h):
    with pytest.raises(ScriptError):
        h.perform('<bml><head id="nod1" lexeme="NOD"/></bml>', "noid.xml")
    h.run(1.0)
    assert h.warnings() == [("noid.xml:1:1", "PARSING_FAILURE")]  # no block id to name: its location
    assert not h.of("blockProgress") and h.engine.sequences() == 0


def test_face(h):
    h.perform('<bml id="bml1"><faceLexeme id="face1" lexeme="happy" amount="0.8" start="0.2" end="2"/></bml>')
    h.run()
    h.assert_one_behaviour("face1", FACE, 0.2, 2.0)


def test_beat_gesture(h):
    h.perform('<bml id="bml1"><gesture id="g1" lexeme="BEAT"/></bml>')
    h.run()
    h.assert_one_behaviour("g1", GESTURE, 0.0)


def test_speech_with_syncs(h):
    h.perform(
        '<bml id="bml1"><speech id="speech1" start="0.5"><text>Good <sync id="s1"/> morning, and '
        '<sync id="s2"/> welcome.</text></speech></bml>'
    )
    h.run()
    h.assert_syncs_in_order("bml1", "speech1", ("start", "s1", "s2", "end"))
    h.assert_linked(h.relative("bml1", "speech1", "start"), 0.5)
    h.assert_block_starts_and_ends("bml1")
    voiced = h.engine.kernel.speech_planners.names()  # with a voice: none; without, the one notice
    assert h.warnings() == ([] if voiced else [("bml1:speech1", "SPEECH_ESTIMATED")])
    h.assert_no_duplicates()


@pytest.mark.parametrize("order", ["speech first", "nod first"])
def test_a_nod_timed_to_a_speech_sync(h, order):
    speech = '<speech id="speech1" start="1"><text>Here is <sync id="s1"/> the point.</text></speech>'
    nod = '<head id="nod1" lexeme="NOD" start="speech1:s1"/>'
    h.perform(f'<bml id="bml1">{speech + nod if order == "speech first" else nod + speech}</bml>')
    h.run()
    h.assert_syncs_in_order("bml1", "speech1", ("start", "s1", "end"))
    h.assert_syncs_in_order("bml1", "nod1", GESTURE)
    h.assert_linked(h.relative("bml1", "speech1", "start"), 1.0)
    h.assert_linked(h.sync("bml1", "speech1", "s1"), h.sync("bml1", "nod1", "start"))
    h.assert_block_starts_and_ends("bml1")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_overlapping_gazes_one_warning_naming_the_one_cut_short(h):
    h.perform(
        '<bml id="bml1"><gaze id="gaze1" target="camera" start="0.5" end="3"/>'
        '<gaze id="gaze2" target="user" start="1.5" end="4"/></bml>'
    )
    h.run()
    h.assert_warnings(("bml1:gaze1", "IMPOSSIBLE_TO_SCHEDULE"))  # one problem, one warning
    (text,) = [m.text for m in h.of("warningFeedback")]
    assert "'gaze1'" in text and "'gaze2'" in text and "<bml>:1:" in text  # names both; the location
    h.assert_syncs_in_order("bml1", "gaze2", GAZE)
    h.assert_linked(h.relative("bml1", "gaze2", "start"), 1.5)
    h.assert_linked(h.relative("bml1", "gaze2", "end"), 4.0)
    h.assert_block_starts_and_ends("bml1")
    h.assert_no_duplicates()


def test_pointing_at_a_scene_target(h):
    h.realizer.set_target("lamp", (0.6, -1.5, 1.3))
    h.perform('<bml id="bml1"><pointing id="point1" target="lamp" mode="RIGHT_HAND" start="0.5" end="3"/></bml>')
    h.run()
    h.assert_one_behaviour("point1", GESTURE, 0.5, 3.0)


def test_append(h):
    h.perform(f'<bml id="bml1">{SPEECH}</bml>')
    h.perform(f'<bml id="bml2" composition="APPEND">{SPEECH}</bml>')
    h.run()
    for block in ("bml1", "bml2"):
        h.assert_syncs_in_order(block, "speech1", SPAN)
        assert h.block(block, "end")[0] - h.block(block, "start")[0] > 1.0
    h.assert_after("bml2", "bml1")
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_append_then_replace_then_the_same_ids_again(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}</bml>')
    h.perform(f'<bml id="bml2" composition="APPEND">{SPEECH}</bml>')
    h.run(1.0)
    h.perform('<bml id="bml3" composition="REPLACE"><head id="nod1" lexeme="NOD"/></bml>')
    h.run()
    h.assert_block_starts_and_ends("bml1", "bml3", ended_only=("bml2",))  # bml2 never began
    assert h.block("bml1", "end")[1] == h.block("bml2", "end")[1] == "INTERRUPTED"
    h.assert_linked(h.block("bml1", "end")[0], 1.0)
    h.assert_after("bml3", "bml1")
    h.messages.clear()
    h.perform(f'<bml id="bml1">{SPEECH}</bml>')  # ids used again: new blocks
    h.perform(f'<bml id="bml2" composition="APPEND">{SPEECH}</bml>')
    h.run()
    h.assert_block_starts_and_ends("bml1", "bml2")
    assert h.block("bml1", "end")[1] == h.block("bml2", "end")[1] == "DONE"
    h.assert_after("bml2", "bml1")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_replace_during_a_long_speech(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}<head id="nod1" lexeme="NOD" start="speech1:s1"/></bml>')
    h.run(0.7)
    before = len(h.messages)
    h.perform('<bml id="bml2" composition="REPLACE"><head id="nod2" lexeme="SHAKE"/></bml>')
    interrupted = [m for m in h.messages[before:] if etree.QName(m).localname == "syncPointProgress"]
    h.run()
    # the interruption reports the speech's remaining syncs at once; the nod had not begun: nothing
    assert [m.get("id") for m in interrupted] == ["bml1:speech1:s1", "bml1:speech1:end"]
    h.assert_linked(h.sync("bml1", "speech1", "end"), 0.7)
    assert h.block("bml1", "end") == (pytest.approx(h.sync("bml1", "speech1", "end")), "INTERRUPTED")
    h.assert_after("bml2", "bml1")
    assert not [fid for fid, _ in h.sync_list() if fid.startswith("bml1:nod1:")]
    h.assert_syncs_in_order("bml1", "speech1", ("start", "s1", "end"))
    h.assert_syncs_in_order("bml2", "nod2", GESTURE)
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_posture_shift(h):
    h.perform(
        '<bml id="bml1"><postureShift id="pose1" start="0.5" end="2.5"><stance type="STANDING"/>'
        '<pose part="ARMS" lexeme="ARMS_CROSSED"/></postureShift></bml>'
    )
    h.run()
    h.assert_one_behaviour("pose1", SPAN, 0.5, 2.5)


def test_gaze_shift(h):
    h.perform('<bml id="bml1"><gazeShift id="gaze1" target="user" start="0.3" end="1.2"/></bml>')
    h.run()
    h.assert_one_behaviour("gaze1", SPAN, 0.3, 1.2)


def test_a_parameter_change_from_another_block(h):
    h.perform('<bml id="bml1"><faceLexeme id="face1" lexeme="happy" amount="0.4" start="0" end="4"/></bml>')
    h.run(0.5)
    h.perform(
        '<bml id="bml2"><bmla:parametervaluechange id="pvc1" target="bml1:face1" paramId="amount" start="0" '
        'end="1"><bmla:trajectory type="linear" targetValue="1"/></bmla:parametervaluechange></bml>'
    )
    h.run()
    h.assert_syncs_in_order("bml1", "face1", FACE)
    h.assert_syncs_in_order("bml2", "pvc1", SPAN)
    h.assert_linked(h.sync("bml2", "pvc1", "end") - h.sync("bml2", "pvc1", "start"), 1.0)
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_a_speech_volume_change_is_realized_and_a_rate_change_is_one_warning(h):
    change = (
        '<bml id="{}"><bmla:parametervaluechange id="pvc1" target="bml1:speech1" paramId="{}" '
        'start="0" end="1"><bmla:trajectory type="linear" targetValue="50"/></bmla:parametervaluechange></bml>'
    )
    h.perform(f'<bml id="bml1">{LONG_SPEECH}</bml>')
    h.run(0.5)
    h.perform(change.format("bml2", "volume"))
    h.run(0.2)
    h.perform(change.format("bml3", "rate"))
    h.run()
    warned = [("bml3:pvc1", "CUSTOM_ATTRIBUTE_NOT_SUPPORTED")]  # the voice plans a speech whole
    if importlib.util.find_spec("embr_speech_espeak") is None:  # no voice: no sound to make quieter
        warned.append(("bml2:pvc1", "CUSTOM_ATTRIBUTE_NOT_SUPPORTED"))
    h.assert_warnings(*warned)
    assert h.block("bml1", "end")[1] == "DONE"


def test_preplan_and_activate(h):
    h.perform(f'<bml id="bml1" bmla:preplan="true">{SPEECH}</bml>')
    h.run(0.5)
    assert h.starts() == [] and [p[0].get(BMLA_STATUS) for p in h.of("predictionFeedback")] == ["PENDING"]
    h.perform(
        '<bml id="bml2"><head id="nod1" lexeme="NOD"/><bmla:activate id="a1" target="bml1" start="nod1:end"/></bml>'
    )
    h.run()
    h.assert_syncs_in_order("bml1", "speech1", SPAN)
    h.assert_syncs_in_order("bml2", "nod1", GESTURE)
    h.assert_linked(h.sync("bml1", "speech1", "start"), h.sync("bml2", "nod1", "end"))
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_on_start_activates_a_chain_of_preplanned_blocks(h):
    h.perform(f'<bml id="bml1" bmla:preplan="true">{SPEECH}</bml>')
    h.perform('<bml id="bml2" bmla:preplan="true" bmla:onStart="bml1"><head id="nod1" lexeme="NOD"/></bml>')
    h.run(0.5)
    assert h.starts() == []
    h.perform('<bml id="bml3" bmla:onStart="bml2"><gesture id="g1" lexeme="BEAT"/></bml>')
    h.run()
    h.assert_block_starts_and_ends("bml1", "bml2", "bml3")
    assert h.starts() == ["bml3", "bml2", "bml1"]
    for block in ("bml1", "bml2"):
        h.assert_linked(h.block(block, "start")[0], h.block("bml3", "start")[0])
    h.assert_syncs_in_order("bml1", "speech1", SPAN)
    h.assert_warnings()
    h.assert_no_duplicates()


def test_append_after_chains(h):
    h.perform(f'<bml id="bml1">{SPEECH}</bml>')
    h.perform(f'<bml id="bml2" bmla:appendAfter="bml1">{SPEECH}</bml>')
    h.perform(f'<bml id="bml3" bmla:appendAfter="bml2">{SPEECH}</bml>')
    h.perform('<bml id="bml4" bmla:appendAfter="bml2"><head id="nod1" lexeme="NOD"/></bml>')
    h.run()
    h.assert_after("bml2", "bml1")
    h.assert_after("bml3", "bml2")
    h.assert_after("bml4", "bml2")
    for block in ("bml1", "bml2", "bml3"):
        h.assert_syncs_in_order(block, "speech1", SPAN)
    h.assert_syncs_in_order("bml4", "nod1", GESTURE)
    h.assert_block_starts_and_ends("bml1", "bml2", "bml3", "bml4")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_an_appended_block_follows_an_interrupted_one_at_once(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}</bml>')
    h.perform('<bml id="bml2" bmla:appendAfter="bml1"><head id="nod1" lexeme="NOD"/></bml>')
    h.perform('<bml id="bml3"><bmla:interrupt id="i1" target="bml1" start="1"/></bml>')
    h.run()
    h.assert_linked(h.block("bml1", "end")[0], 1.0)
    h.assert_after("bml2", "bml1")  # not at bml1's predicted end
    h.assert_warnings()


def test_interrupt_a_block(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}<head id="nod1" lexeme="NOD" start="speech1:s1"/></bml>')
    h.run(0.3)
    h.perform('<bml id="bml2"><bmla:interrupt id="i1" target="bml1" start="1"/></bml>')
    h.run()
    assert h.block("bml1", "end")[1] == "INTERRUPTED"
    h.assert_linked(h.block("bml1", "end")[0], h.block("bml2", "start")[0] + 1.0)
    h.assert_linked(h.sync("bml1", "speech1", "end"), h.block("bml1", "end")[0])
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


@pytest.mark.parametrize("which", ['include="speech1"', 'exclude="nod1"'])
def test_interrupt_a_behaviour_with_include_or_exclude(h, which):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}<head id="nod1" lexeme="NOD" repetition="3" start="0.5"/></bml>')
    h.perform(f'<bml id="bml2"><bmla:interrupt id="i1" target="bml1" {which} start="1"/></bml>')
    h.run()
    h.assert_linked(h.sync("bml1", "speech1", "end"), 1.0)  # the speech stops at once
    h.assert_syncs_in_order("bml1", "nod1", GESTURE)  # the nod goes on to its own end
    assert h.sync("bml1", "nod1", "end") > 1.5
    end, status = h.block("bml1", "end")
    assert status == "INTERRUPTED" and end == pytest.approx(h.sync("bml1", "nod1", "end"), abs=FRAME)
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


def test_interrupting_an_unknown_behaviour_is_one_warning_naming_it(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}</bml>')
    h.perform('<bml id="bml2"><bmla:interrupt id="i1" target="bml1" include="speech9" start="0.5"/></bml>')
    h.run()
    h.assert_warnings(("bml2:i1", "CUSTOM_ATTRIBUTE_NOT_SUPPORTED"))
    assert "'speech9'" in h.of("warningFeedback")[-1].text
    assert h.block("bml1", "end")[1] == "DONE"


def test_an_engine_stop_interrupts_the_block_at_once(h):
    h.perform(f'<bml id="bml1">{LONG_SPEECH}</bml>')
    h.run(0.6)
    h.engine.stop(range(h.engine.sequences()))
    h.run()
    assert h.block("bml1", "end")[1] == "INTERRUPTED"
    h.assert_linked(h.block("bml1", "end")[0], 0.6)
    h.assert_syncs_in_order("bml1", "speech1", ("start", "s1", "end"))


@pytest.mark.parametrize("hand, conflict", [("LEFT_HAND", False), ("RIGHT_HAND", True)])
def test_chunking(h, hand, conflict):
    h.perform('<bml id="bml1"><gesture id="g1" lexeme="BEAT" mode="RIGHT_HAND"/></bml>')
    h.perform(f'<bml id="bml2" bmla:chunkAfter="bml1"><gesture id="g1" lexeme="BEAT" mode="{hand}"/></bml>')
    h.run()
    h.assert_syncs_in_order("bml1", "g1", GESTURE)
    h.assert_syncs_in_order("bml2", "g1", GESTURE)
    relax = h.sync("bml1", "g1", "relax")
    h.assert_linked(relax, h.sync("bml2", "g1", "start"))  # starts at the other's relax
    if conflict:  # the same arm: its retraction is cut, the two join (relax = end)
        h.assert_linked(relax, h.sync("bml1", "g1", "end"))
    else:  # the other arm: the retraction goes on
        assert h.sync("bml1", "g1", "end") > relax + 0.2
    assert h.block("bml1", "end")[1] == h.block("bml2", "end")[1] == "DONE"
    h.assert_block_starts_and_ends("bml1", "bml2")
    h.assert_warnings()
    h.assert_no_duplicates()


@pytest.mark.parametrize("form", ["APPEND-AFTER", "chunk-after"])
def test_a_pre_1_0_append_after_or_chunk_after_composition_is_read_as_bmla(h, form):
    h.perform('<bml id="bml1"><gesture id="g1" lexeme="BEAT" mode="RIGHT_HAND"/></bml>')
    h.perform(f'<bml id="bml2" composition="{form}(bml1)"><head id="nod1" lexeme="NOD"/></bml>', "old.xml")
    h.run()
    if form == "APPEND-AFTER":
        h.assert_after("bml2", "bml1")
    else:
        h.assert_linked(h.block("bml2", "start")[0], h.sync("bml1", "g1", "relax"))
    h.assert_warnings(("bml2", "UPGRADED"))  # one located upgrade warning
    assert h.of("warningFeedback")[-1].text.startswith("old.xml:1:")


def test_waiting_preplanned_and_refused_blocks_keep_the_rules():
    """Every accepted block ends once, a refused one changes nothing, stops from outside count."""
    h = Harness()
    h.perform('<bml id="p" bmla:preplan="true"/>')
    h.realizer.interrupt("p")  # a preplanned block, even an empty one, can be interrupted: it ends unbegun
    h.realizer.activate("p")
    h.perform(f'<bml id="b1">{SPEECH}</bml>')
    h.perform('<bml id="a" composition="APPEND"/>')
    h.perform('<bml id="a"><head id="nod1" lexeme="NOD"/></bml>')  # the waiting "a" is replaced: it ends
    refused = (
        '<bml id="r" composition="REPLACE"><embr:script xmlns:embr="urn:embr-python:bml:1" id="s1">'
        "BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:+0\n  BEGIN K_POSE\n    TIME_POINT:+500\n"
        "    BEGIN POSE_TARGET\n      BODY_GROUP:rarm\n      POSE_KEY:no_such_pose\n    END\n  END\n"
        "END</embr:script></bml>"
    )
    with pytest.raises(ScriptError):
        h.perform(refused)
    with pytest.raises(ScriptError):
        h.perform('<bml id="x" characterId="Nobody"><head id="nod1" lexeme="NOD"/></bml>')
    h.run()
    assert h.ends().count("p") == 1 and "p" not in h.starts() and h.block("p", "end")[1] == "INTERRUPTED"
    assert h.ends().count("a") == 2 and h.starts() == ["b1", "a"]  # the replaced one never began
    assert h.block("b1", "end")[1] == "DONE"  # the refused REPLACE changed nothing
    assert "r" not in h.starts() + h.ends() and "x" not in h.starts() + h.ends()

    h = Harness()
    h.perform(f'<bml id="b1">{LONG_SPEECH}</bml>')
    h.run(0.2)
    h.engine.stop(range(h.engine.sequences()))  # stopped from outside before its first frame came: no start
    h.perform('<bml id="b2"><head id="nod1" lexeme="NOD" repetition="4"/></bml>')
    h.perform('<bml id="b3" composition="APPEND"><head id="nod1" lexeme="NOD"/></bml>')
    h.run(0.5)
    h.engine.submit("TIME_RESET\n", "reset.embr", "embrscript")  # b2 ends; b3 starts and runs to its end
    h.run()
    assert h.block("b2", "end")[1] == "INTERRUPTED" and h.block("b3", "end")[1] == "DONE"
    h.assert_after("b3", "b2")
    h.assert_syncs_in_order("b3", "nod1", GESTURE)


def test_references_within_one_submission_and_chunks_across_characters():
    h = Harness("Bea")
    warnings = h.perform(
        f'<blocks><bml {NS} id="a" bmla:appendAfter="b"><head id="h1" lexeme="NOD"/></bml>'
        f'<bml {NS} id="b"><head id="h2" lexeme="NOD" start="a:h1:end"/></bml></blocks>'
    )
    assert [x.subject for x in warnings] == ["a"] and "comes later" in warnings[0].message  # not waited for
    h.run()
    h.assert_linked(h.sync("b", "h2", "start"), h.sync("a", "h1", "end"))  # an earlier block's sync: known
    h.messages.clear()
    h.perform('<bml id="c1"><gesture id="g1" lexeme="BEAT" mode="RIGHT_HAND"/></bml>')
    h.perform(
        '<bml id="c2" characterId="Bea" bmla:chunkAfter="c1"><gesture id="g1" lexeme="BEAT" mode="RIGHT_HAND"/></bml>'
    )
    h.run()
    h.assert_linked(h.block("c2", "start")[0], h.sync("c1", "g1", "relax"))
    assert h.sync("c1", "g1", "end") > h.sync("c1", "g1", "relax") + 0.2  # Bea's arm is not Amber's: no cut


def test_the_realizer_api_refuses_wrong_arguments_and_changes_nothing(h):
    from embr_kernel.core.errors import ConfigError, UsageError

    h.perform(f'<bml id="bml1">{SPEECH}</bml>')
    for call in (
        lambda: h.realizer.submit(b"<bml/>"),
        lambda: h.realizer.submit("<bml/>", None),
        lambda: h.realizer.interrupt(1),
        lambda: h.realizer.interrupt("bml1", include="speech1"),
        lambda: h.realizer.activate(None),
        lambda: h.realizer.set_target(3, (0, 0, 0)),
    ):
        with pytest.raises(UsageError):
            call()
    with pytest.raises(ConfigError):
        h.realizer.set_target("lamp", (0, float("nan"), 1))
    h.run()
    assert h.block("bml1", "end")[1] == "DONE" and h.starts() == ["bml1"]
