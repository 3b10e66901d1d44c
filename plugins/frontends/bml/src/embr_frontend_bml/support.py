"""What of BML 1.0 this front-end reads and realizes: the support matrix (``embr bml support``).

One row per element, attribute group, sync, constraint, mode, extension and feedback message:
whether it is parsed (read, checked, located), realized (it moves the character or reaches the
caller), and how. The README's matrix is this table (a test keeps them equal).
"""

from __future__ import annotations

ROWS = (
    # (feature, parsed, realized, notes)
    (
        "`<bml>` id, characterId, composition",
        "yes",
        "yes",
        "composition MERGE / APPEND / REPLACE through `BMLRealizer`",
    ),
    (
        "`<speech>` with `<text>` and `<sync id>`",
        "yes",
        "yes",
        "timed by the voice (espeak-ng: each sync at its SSML mark; planned in parallel, once) or the text estimate; "
        "visemes from the lip-sync model's curves (keys where they bend, within 0.03); rigid; the voice's audio "
        "written by bakes (`OUT.speech-BLOCK-ID.wav`)",
    ),
    (
        "`<gesture>` lexeme, mode, repetition",
        "yes",
        "yes",
        "25 lexicon gestures (plus plugins' and embr.toml's), either "
        "hand or both; repeated strokes; scaled by arm length",
    ),
    ("`<pointing>` target, mode", "yes", "yes", "index toward a scene target, reach scaled by arm length, eyes on it"),
    ("`<head>` lexeme, repetition, amount", "yes", "yes", "NOD, SHAKE, TILT_LEFT/RIGHT, TOSS as look-at keys"),
    (
        "`<headDirectionShift>` target",
        "yes",
        "yes",
        "the head turns to the target by the stroke and stays; later head movements are made about it",
    ),
    (
        "`<gaze>` target, influence, offsetAngle, offsetDirection",
        "yes",
        "yes",
        "look-at of eyes / headNeck / headThorax / headAbdomen",
    ),
    ("`<gazeShift>`", "yes", "yes", "the look-at stays, and later gazes return to it"),
    ("`<faceLexeme>` lexeme, amount", "yes", "yes", "17 core lexemes, 8 emotions, wink: morph weights"),
    ("`<faceFacs>` au, side, amount (core or coreextensions)", "yes", "yes", "22 action units on the mesh's morphs"),
    ("`<faceShift>`", "yes", "yes", "the face stays"),
    (
        "`<posture>`, `<postureShift>` with `<stance>`",
        "yes",
        "yes",
        "STANDING, SITTING (an unseen seat), CROUCHING: the pelvis moved over planted feet (ROOT_CONSTRAINT, leg IK); "
        "LYING warned; `<posture>` returns at its end",
    ),
    (
        "`<pose part lexeme>` in a posture",
        "yes",
        "yes",
        "8 lexicon pose parts (arms crossed, akimbo, …), moved with the stance",
    ),
    (
        "`<locomotion>` target, manner",
        "yes",
        "yes",
        "the subset: a straight walk on a flat floor to a scene target or `x y`, turning in place first; "
        "WALK, RUN (others walked, warned); procedural steps, planted feet; no path planning",
    ),
    ("`<wait>`", "yes", "yes", "timing; its syncs are engine markers: feedback at the times reached"),
    (
        '`<embr:script>` (inline EMBRScript), `<description type="application/x-embrscript">`',
        "yes",
        "yes",
        "its key poses' FEEDBACK_IDs are its syncs, warped onto the solved times; a description replaces the core form",
    ),
    ("sync references `beh:sync±offset`, numbers", "yes", "yes", "difference constraints"),
    ("sync references `beh:stroke:n`", "yes", "yes", "the n-th stroke of a repeated gesture or head movement"),
    (
        "sync references `block:beh:sync` (extension)",
        "yes",
        "yes",
        "through `BMLRealizer`: the other block's actual times once reached, else predicted",
    ),
    ("`<constraint>` synchronize, before, after", "yes", "yes", "as the standard reads them"),
    ("`<required>`", "yes", "yes", "never relaxed: an infeasible required part fails the block"),
    (
        "behaviours sharing an arm, the head or the gaze",
        "-",
        "yes",
        "the later wins (one warning names both); close ones skip the rest pose between them (co-articulation)",
    ),
    ("solver", "yes", "yes", "Bellman–Ford feasibility naming the cycle, HiGHS optimum, culprits dropped"),
    (
        "expressivity per behaviour (embr:spc/tmp/pwr/fld, gretabml)",
        "yes",
        "yes",
        "a nucleus on the stroke, planned with by the solver, every sync kept on its solved time; REP = extra strokes; "
        "OPN/TEN warned",
    ),
    (
        "`bmla:interrupt`, `appendAfter`, `chunkAfter`, `onStart`",
        "yes",
        "yes",
        "as AsapRealizer: start after the targets end / at their "
        "relax (a shared arm, head or gaze joins: relax = end); "
        "onStart activates preplanned blocks (`BMLRealizer`)",
    ),
    (
        'pre-1.0 `composition="APPEND-AFTER(…)"` / `CHUNK-AFTER(…)`',
        "upgraded",
        "yes",
        "read as `bmla:appendAfter` / `chunkAfter`, one located warning",
    ),
    (
        "`<bmla:interrupt target include exclude>` (behaviour)",
        "yes",
        "yes",
        "interrupts the target, or only those behaviours, at its start (`BMLRealizer`)",
    ),
    (
        "`bmla:preplan` / `<bmla:activate>`, `BMLRealizer.activate`",
        "yes",
        "yes",
        "solved and checked at once, started on activation; prediction sent again",
    ),
    (
        "`<bmla:parametervaluechange>`, `<bmla:trajectory>` linear/instant",
        "yes",
        "yes",
        "declared (autonomous) parameters anywhere; `amount` of a "
        "running face behaviour or head movement (`BMLRealizer`); "
        "no jump; a running speech's volume (its sound from then on); its rate/pitch: a warning",
    ),
    (
        "`<bmlt:blinkemitter>`, `<bmlt:breathingemitter>`",
        "yes",
        "yes",
        "avgwaitingtime → blinkProbability / breathingFrequency (range: the behaviours' own spread)",
    ),
    (
        "`bmlt:dynamic` on `<gaze>`",
        "yes",
        "yes",
        "through `BMLRealizer`: every 0.1 s from ready to relax the look-at turns to where the target is then",
    ),
    (
        "scene targets: built-ins, instances' heads, `instance:joint`, `[frontends.bml] targets`, `set_target`",
        "yes",
        "yes",
        "unknown: `NO_SUCH_TARGET` listing the known ones",
    ),
    (
        "plugins' elements and lexicons (hook `register_frontend_extensions`)",
        "yes",
        "yes",
        "an element handler is timed like a core behaviour; `embr_frontend_bml.extensions`",
    ),
    (
        "other namespaces' elements and attributes",
        "kept",
        "no",
        "CUSTOM_BEHAVIOUR / CUSTOM_ATTRIBUTE_NOT_SUPPORTED, located",
    ),
    (
        "`<blockProgress>`",
        "-",
        "yes",
        "start and end at the frame they happen (DONE, or INTERRUPTED "
        "at the interruption), bmla:status, bmla:posixTime",
    ),
    ("`<syncPointProgress>`", "-", "yes", "every sync once, at the frame that reached it; an interruption's at once"),
    ("`<predictionFeedback>`", "-", "yes", "the block's predicted start and end, and each behaviour's predicted syncs"),
    (
        "`<warningFeedback>`",
        "-",
        "yes",
        "one per problem: id `block:behaviour` (or the block), its type, the location in its text",
    ),
    (
        "pre-1.0: EMBOTS, SmartBody (`<act>`, SSML marks), Greta (`<tm>`, gretabml, fml-apml)",
        "upgraded",
        "yes",
        "a located warning per construct; `embr bml upgrade`; sbm:, FML and the like reported",
    ),
    ("JSON BML (Performs)", "upgraded", "in part", "one block; sign-language attributes reported"),
)


def markdown() -> str:
    lines = ["| feature | parsed | realized | notes |", "|---|---|---|---|"]
    lines += [f"| {f} | {p} | {r} | {n} |" for f, p, r, n in ROWS]
    return "\n".join(lines) + "\n"
