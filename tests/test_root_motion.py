"""Where the whole body stands: ROOT_CONSTRAINT (stances on planted feet, walking in procedural
steps) and BML's posture, postureShift, locomotion and headDirectionShift on top of it."""

import math

import numpy as np
import pytest
from lxml import etree

from embr_kernel.core import description as d
from embr_kernel.core.errors import ScriptError

embrscript = pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
pytest.importorskip("embr_actuator_skeletal", reason="embr-actuator-skeletal is not installed")
pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")

FPS = 60
NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'


def engine():
    from embr_kernel import Config, Kernel
    from embr_kernel.engine import Engine

    off = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=off)))


def frames(made, until: float):
    """(time, root translation, root rotation, ankle positions (2, 3), world positions) per frame."""
    character = made.instances["Amber"].character
    ankles = [character.joint("foot.Left"), character.joint("foot.Right")]
    out = []
    frame = round(made.time * FPS)
    while frame / FPS <= until + 1e-9:
        made.advance(frame / FPS)
        pose = made.pose("Amber")
        position, _ = character.skeleton.world(pose.rotation, pose.translation)
        out.append((frame / FPS, pose.translation[0].copy(), pose.rotation[0].copy(), position[ankles], position))
        frame += 1
    return out


def root_script(*keys) -> str:
    """A sequence of K_POSEs, each (ms, "TARGET…" lines) of one ROOT_CONSTRAINT."""
    body = "".join(f"BEGIN K_POSE\nTIME_POINT:+{ms}\nBEGIN ROOT_CONSTRAINT\n{lines}\nEND\nEND\n" for ms, lines in keys)
    return f"BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:+0\n{body}END\n"


def heading_of(rotation, rest_rotation) -> float:
    from embr_kernel.core import quaternion
    from embr_kernel.core.conventions import FORWARD

    f = quaternion.rotate(quaternion.multiply(rotation, quaternion.conjugate(rest_rotation)), FORWARD)
    return math.degrees(math.atan2(f[0], -f[1]))


# -- EMBRScript ------------------------------------------------------------------------------------


def test_root_constraint_reads_formats_and_round_trips():
    text = root_script((1000, "TARGET:0;-1.5;0\nHEADING:90\nLEAN:10\nGAIT:walk\nFEEDBACK_ID:there"))
    script = embrscript.parse(text, "walk.embr")
    (c,) = script.sequences[0].elements[0].constraints
    assert c == d.RootConstraint((0.0, -1.5, 0.0), 90.0, 10.0, "WALK", "there")
    assert d.kind_of(c) == "ROOT_CONSTRAINT"
    assert embrscript.parse(embrscript.format_script(script)) == script


def test_a_wrong_gait_is_a_located_error_and_a_body_group_a_warning():
    with pytest.raises(ScriptError) as error:
        embrscript.parse(root_script((1000, "TARGET:0;-1;0\nGAIT:HOP")), "hop.embr")
    assert "hop.embr:8:6:" in str(error.value) and "GAIT 'HOP'" in str(error.value) and "WALK, RUN" in str(error.value)
    script = embrscript.parse(root_script((1000, "TARGET:0;0;-0.2\nBODY_GROUP:lleg")), "b.embr")
    assert any("BODY_GROUP has no effect" in w.message for w in script.warnings)


def test_a_stance_change_lowers_the_pelvis_over_planted_feet():
    made = engine()
    rest = made.instances["Amber"].character.rest_pose()
    made.submit(root_script((1000, "TARGET:0;0.1;-0.3\nLEAN:12"), (2000, "TARGET:0;0;0")), "crouch.embr")
    track = frames(made, 2.2)
    start_ankles = track[0][3]
    for _, _, _, ankles, _ in track:
        assert np.abs(ankles - start_ankles).max() < 0.003  # the feet stay where they were
    at_key = next(f for f in track if f[0] >= 1.0 - 1e-9)
    assert at_key[1] - rest.translation[0] == pytest.approx([0.0, 0.1, -0.3], abs=1e-3)
    spine = made.instances["Amber"].character.joint("spine4")
    lean = lambda f: f[4][spine][1] - f[1][1]  # noqa: E731 (the chest ahead of the pelvis: −y)
    assert lean(at_key) < lean(track[0]) - 0.05  # the chest leans forward over the knees
    assert track[-1][1] == pytest.approx(rest.translation[0], abs=1e-3)  # up again


def test_walking_arrives_on_time_with_feet_planted_between_swings():
    made = engine()
    character = made.instances["Amber"].character
    rest = character.rest_pose()
    made.submit(root_script((2500, "TARGET:0.5;-1.5;0\nHEADING:45\nGAIT:WALK")), "walk.embr")
    track = frames(made, 3.0)
    floor = track[0][3][:, 2].min()
    arrived = next(f for f in track if f[0] >= 2.5 - 1e-9)
    assert arrived[1][:2] - rest.translation[0][:2] == pytest.approx([0.5, -1.5], abs=1e-3)
    assert heading_of(arrived[2], rest.rotation[0]) == pytest.approx(45.0, abs=0.5)
    steps = 0
    for foot in (0, 1):
        heights = np.array([f[3][foot, 2] for f in track])
        assert heights.min() > floor - 0.003  # never through the floor
        planted = heights < floor + 0.001
        steps += int(np.sum(np.diff(planted.astype(int)) == -1))  # lift-offs
        spots = np.array([f[3][foot] for f in track])
        runs = np.split(np.arange(len(track)), np.flatnonzero(np.diff(planted.astype(int))) + 1)
        for run in runs:
            if planted[run[0]] and len(run) > 1:
                assert np.abs(spots[run] - spots[run[0]]).max() < 0.003  # no sliding while planted
    assert steps >= 4  # 1.58 m at 0.5 m a step, and the closing step
    left, right = arrived[3]
    assert math.dist(left[:2], right[:2]) == pytest.approx(math.dist(track[0][3][0][:2], track[0][3][1][:2]), abs=0.02)


def test_arms_keep_their_agent_space_target_while_the_body_walks():
    made = engine()
    character = made.instances["Amber"].character
    text = root_script((2000, "TARGET:0.3;-0.4;0\nGAIT:WALK"))
    text += (
        "BEGIN K_POSE_SEQUENCE\nCHARACTER:Amber\nSTART:+0\nBEGIN K_POSE\nTIME_POINT:+2000\n"
        "BEGIN POSITION_CONSTRAINT\nBODY_GROUP:rarm\nJOINT:rhand\nTARGET:0.1;-0.75;0.35\nEND\nEND\nEND\n"
    )
    made.submit(text, "walk_and_reach.embr")
    track = frames(made, 2.0)
    assert track[-1][4][character.joint("rhand")] == pytest.approx([0.1, -0.75, 0.35], abs=0.01)


# -- BML ---------------------------------------------------------------------------------------------

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")


def realizer():
    made = engine()
    messages = []
    realized = bml.BMLRealizer(made)
    realized.on_feedback(lambda text: messages.append(etree.fromstring(text)))
    return made, realized, messages


def synced(messages) -> dict[str, float]:
    return {
        m.get("id"): float(m.get("globalTime")) for m in messages if etree.QName(m).localname == "syncPointProgress"
    }


def test_locomotion_walks_to_the_point_and_reports_its_syncs_when_reached():
    made, realized, messages = realizer()
    rest = made.instances["Amber"].character.rest_pose()
    text = f'<bml {NS} id="b1"><locomotion id="w1" target="1 -2" manner="WALK"/></bml>'
    realized.submit(text, "walk.xml")
    (solved,), _ = bml.solve_text(text, "walk.xml")
    times = {sync: t for (_, sync), t in solved.times.items()}
    assert times["ready"] > 0.1  # it turns toward the target first
    assert times["relax"] - times["ready"] == pytest.approx(math.hypot(1, 2) / 1.2, abs=0.05)  # walking pace
    track = frames(made, times["end"] + 0.2)
    reported = synced(messages)
    assert set(reported) == {f"b1:w1:{s}" for s in ("start", "ready", "relax", "end")}
    arrived = next(f for f in track if f[0] >= reported["b1:w1:relax"] - 1e-9)
    assert arrived[1][:2] - rest.translation[0][:2] == pytest.approx([1.0, -2.0], abs=0.01)
    assert heading_of(arrived[2], rest.rotation[0]) == pytest.approx(math.degrees(math.atan2(1, 2)), abs=0.5)


def test_locomotion_manners_and_targets():
    script = bml.parse(f'<bml {NS} id="b1"><locomotion id="w1" target="0 -1" manner="SNEAK"/></bml>', "s.xml")
    assert any("manner 'SNEAK' is walked" in w.message for w in script.warnings)
    roots = [c for _, _, c in script.constraints() if isinstance(c, d.RootConstraint)]
    assert roots and all(c.gait in ("WALK", None) for c in roots)
    script = bml.parse(f'<bml {NS} id="b1"><locomotion id="w1" target="nowhere"/></bml>', "n.xml")
    assert any("[NO_SUCH_TARGET]" in w.message and "nowhere" in w.message for w in script.warnings)
    running = bml.parse(f'<bml {NS} id="b1"><locomotion id="w1" target="0 -4" manner="RUN"/></bml>')
    walking = bml.parse(f'<bml {NS} id="b1"><locomotion id="w1" target="0 -4" manner="WALK"/></bml>')
    assert running.sequences[0].elements[-1].time_point.value < walking.sequences[0].elements[-1].time_point.value


def test_a_gesture_after_a_walk_is_made_where_the_body_then_stands():
    text = f'<bml {NS} id="b1"><locomotion id="w1" target="0 -2"/><gesture id="g1" lexeme="BEAT" start="w1:end"/></bml>'
    script = bml.parse(text)
    beat = bml.default_lexicon().find("gesture", "BEAT")
    home = [c for k in beat.keys for c in k.constraints if isinstance(c, d.PositionConstraint)][0].target
    hands = [c.target for _, _, c in script.constraints() if isinstance(c, d.PositionConstraint)]
    assert hands[0] == pytest.approx((home[0], home[1] - 2.0, home[2]), abs=1e-6)


def test_posture_sits_with_arms_crossed_then_stands_again():
    made, realized, messages = realizer()
    character = made.instances["Amber"].character
    rest = character.rest_pose()
    realized.submit(
        f'<bml {NS} id="b1"><posture id="p1" start="0" ready="1" relax="2" end="3">'
        '<stance type="SITTING"/><pose part="ARMS" lexeme="ARMS_CROSSED"/></posture></bml>',
        "sit.xml",
    )
    track = frames(made, 3.2)
    reported = synced(messages)
    assert reported["b1:p1:ready"] == pytest.approx(1.0, abs=1.5 / FPS)
    seated = next(f for f in track if f[0] >= 1.0 - 1e-9)
    stance = bml.default_lexicon().find("stance", "SITTING")
    assert seated[1] - rest.translation[0] == pytest.approx(stance.target, abs=2e-3)
    from embr_frontend_bml.body import Body
    from embr_frontend_bml.locomotion import Ground

    crossed = Body.of(character).fit(bml.default_lexicon().find("pose", "ARMS_CROSSED").constraints)  # its arms
    target = next(c for c in crossed if isinstance(c, d.PositionConstraint) and c.body_group == "rarm").target
    sitting = Ground(stance.target[0], stance.target[1], 0.0, stance.target[2], stance.lean)
    assert seated[4][character.joint("rhand")] == pytest.approx(sitting.point(target), abs=0.02)
    for _, _, _, ankles, _ in track:
        assert np.abs(ankles - track[0][3]).max() < 0.003
    assert track[-1][1] == pytest.approx(rest.translation[0], abs=1e-3)  # standing again at its end


def test_posture_shift_stays_and_lying_is_warned_about():
    made, realized, _ = realizer()
    rest = made.instances["Amber"].character.rest_pose()
    realized.submit(
        f'<bml {NS} id="b1"><postureShift id="s1" start="0" end="1"><stance type="CROUCHING"/></postureShift></bml>'
    )
    track = frames(made, 2.0)
    crouch = bml.default_lexicon().find("stance", "CROUCHING").target
    assert track[-1][1] - rest.translation[0] == pytest.approx(crouch, abs=2e-3)
    warnings = realized.submit(f'<bml {NS} id="b2"><posture id="p1"><stance type="LYING"/></posture></bml>')
    assert any("[BEHAVIOR_TYPE_NOT_SUPPORTED]" in w.message and "LYING" in w.message for w in warnings)


def test_a_block_after_a_walking_block_starts_where_that_one_leaves_the_body():
    made, realized, _ = realizer()
    realized.submit(f'<bml {NS} id="b1"><locomotion id="w1" target="0 -1.5"/></bml>')
    realized.submit(f'<bml {NS} id="b2" composition="APPEND"><locomotion id="w2" target="1 -1.5"/></bml>')
    roots = [c for _, _, c in realized.compiled["b2"].constraints() if isinstance(c, d.RootConstraint)]
    assert roots[0].target[:2] == pytest.approx((0.0, -1.5))  # turns where the first walk arrived
    assert roots[0].heading == pytest.approx(90.0)  # toward (1, -1.5): to its left


def test_head_direction_shift_turns_the_head_and_keeps_it_there():
    made, realized, _ = realizer()
    character = made.instances["Amber"].character
    realized.set_target("lamp", (1.0, -1.5, 0.9))
    realized.submit(f'<bml {NS} id="b1"><headDirectionShift id="h1" target="lamp"/></bml>')
    frames(made, 2.0)
    pose = made.pose("Amber")
    _, world = character.skeleton.world(pose.rotation, pose.translation)
    from embr_kernel.core import quaternion
    from embr_kernel.core.conventions import FORWARD

    bind = character.rest_pose()
    _, rest_world = character.skeleton.world(bind.rotation, bind.translation)
    joint = character.joint("head")
    turned = quaternion.rotate(quaternion.multiply(world[joint], quaternion.conjugate(rest_world[joint])), FORWARD)
    assert turned[0] > 0.2  # turned toward +x (its left), where the lamp is, and still there


def roots(script):
    return [c for _, _, c in script.constraints() if isinstance(c, d.RootConstraint)]


def test_a_second_walk_is_timed_from_where_the_first_arrives():
    from embr_frontend_bml import locomotion

    text = (
        f'<bml {NS} id="b1"><locomotion id="w1" target="0 -3"/><locomotion id="w2" start="w1:end" target="0 0"/></bml>'
    )
    (solved,), _ = bml.solve_text(text, "two.xml")
    turn = solved.time("w2", "ready") - solved.time("w2", "start")
    walk = solved.time("w2", "relax") - solved.time("w2", "ready")
    assert turn == pytest.approx(math.pi / locomotion.TURN_SPEED, abs=0.05)  # it turns round first
    assert walk == pytest.approx(3.0 / locomotion.SPEED["WALK"], abs=0.05)


def test_stances_do_not_pile_up_and_standing_up_takes_time():
    from embr_frontend_bml import locomotion

    text = (
        f'<bml {NS} id="b1"><postureShift id="s1" start="0" end="1"><stance type="SITTING"/></postureShift>'
        '<postureShift id="s2" start="s1:end" end="2"><stance type="STANDING"/></postureShift></bml>'
    )
    assert roots(bml.parse(text))[-1].target == pytest.approx((0.0, 0.0, 0.0))
    text = (
        f'<bml {NS} id="b1"><postureShift id="s1" start="0" end="1"><stance type="SITTING"/></postureShift>'
        '<locomotion id="w1" start="s1:end" target="0 -2"/></bml>'
    )
    (solved,), _ = bml.solve_text(text, "rise.xml")
    sitting = bml.default_lexicon().find("stance", "SITTING").target
    assert solved.time("w1", "ready") - solved.time("w1", "start") >= abs(sitting[2]) / locomotion.RISE_SPEED - 1e-6
    walk = [c for c in roots(bml.parse(text)) if c.gait]
    assert walk[0].target == pytest.approx((0.0, 0.0, 0.0)) and walk[-1].target == pytest.approx((0.0, -2.0, 0.0))


def test_a_gesture_during_a_posture_is_made_for_the_stance():
    text = (
        f'<bml {NS} id="b1"><posture id="p1" start="0" ready="1" relax="4" end="5"><stance type="CROUCHING"/>'
        '</posture><gesture id="g1" lexeme="BEAT" start="2"/></bml>'
    )
    hands = [c.target for _, _, c in bml.parse(text).constraints() if isinstance(c, d.PositionConstraint)]
    beat = bml.default_lexicon().find("gesture", "BEAT")
    home = [c for k in beat.keys for c in k.constraints if isinstance(c, d.PositionConstraint)][0].target
    assert hands[0][2] < home[2] - 0.2  # lowered with the pelvis


def test_blocks_after_or_instead_of_a_walk_start_where_the_body_will_be_or_is():
    made, realized, _ = realizer()
    realized.submit(f'<bml {NS} id="b1"><locomotion id="w1" target="0 -1.5"/></bml>')
    frames(made, 0.6)
    realized.submit(f'<bml {NS} id="b3" composition="REPLACE"><gesture id="g1" lexeme="BEAT"/></bml>')
    hands = [c.target for _, _, c in realized.compiled["b3"].constraints() if isinstance(c, d.PositionConstraint)]
    beat = bml.default_lexicon().find("gesture", "BEAT")
    home = [c for k in beat.keys for c in k.constraints if isinstance(c, d.PositionConstraint)][0].target
    assert hands[0][1] > home[1] - 1.0  # where the body is now (short of the walk's end), not 1.5 m on


def test_root_motion_limits_and_posture_problems_are_reported():
    made = engine()
    with pytest.raises(ScriptError) as error:
        made.submit(root_script((1000, "TARGET:1e300;0;0\nGAIT:WALK")), "far.embr")
    assert "within 1000 m" in str(error.value)
    script = bml.parse(f'<bml {NS} id="b1"><locomotion id="w1" target="1e6 0"/></bml>')
    assert any("[NO_SUCH_TARGET]" in w.message and "at most 1000 m" in w.message for w in script.warnings)
    script = bml.parse(
        f'<bml {NS} id="b1"><posture id="p1"><stance type="SITTING"/>'
        '<pose part="ARMS" lexeme="ARMS_KNOTTED"/></posture></bml>'
    )
    assert any(
        "[CANNOT_CREATE_BEHAVIOR] posture 'p1'" in w.message and "ARMS_KNOTTED" in w.message for w in script.warnings
    )
    assert roots(script)  # the stance is still realized
    script = bml.parse(f'<bml {NS} id="b1"><posture id="p1"><pose part="TAIL" lexeme="ARMS_CROSSED"/></posture></bml>')
    assert any(w.severity == "error" and 'part="TAIL" is not one of ARMS' in w.message for w in script.warnings)
    script = bml.parse(f'<bml {NS} id="b1"><posture id="p1"><stance/></posture></bml>')
    assert any("<stance> has no type" in w.message for w in script.warnings)
