"""``<faceLexeme>``, ``<faceFacs>``, ``<faceShift>``: the lexicon's morph weights × ``amount``,
within each morph's range on the character, reached at ``attackPeak``, held to ``relax``, gone by
``end`` (a faceShift stays)."""

from __future__ import annotations

from collections.abc import Mapping

from embr_kernel.core import description as d

from ..body import Body
from ..context import CompileContext, Compiler, Keys
from ..lexicon import Lexicon
from ..model import Behaviour


def face(b: Behaviour, times: Mapping[str, float], context: CompileContext) -> Keys:
    on, off = _face_morphs(b, context.lexicon, context.body)
    if not on:
        return []
    if b.kind == "faceShift":
        return [(times["end"], "end", on)]
    return [(times["attackPeak"], "attackPeak", on), (times["relax"], "relax", on), (times["end"], "end", off)]


def face_change(b: Behaviour, syncs: Mapping[str, float], reach: float, lexicon: Lexicon, body: Body) -> list[tuple]:
    """A running face behaviour going to its (new) ``amount`` in ``reach`` seconds from now, held
    until its ``relax`` and gone by its ``end`` (``syncs``: seconds from now, negative if passed):
    ``[(seconds, constraints), …]``."""
    on, off = _face_morphs(b, lexicon, body)
    keys = [(reach, on)] if on else []
    if keys and b.kind != "faceShift":
        for sync, pose in (("relax", on), ("end", off)):
            if syncs.get(sync, -1.0) > keys[-1][0]:
                keys.append((syncs[sync], pose))
    return keys


def _face_morphs(b: Behaviour, lexicon: Lexicon, body: Body) -> tuple[tuple, tuple]:
    """The face behaviour's morph targets × ``amount`` (in the body's morph ranges), and the same at 0."""
    amount = float(b.attributes.get("amount", 1.0) or 1.0)
    if b.kind == "faceFacs":
        unit = lexicon.units.get(str(b.attributes.get("au", "")).strip())
        if unit is None:
            raise LookupError(
                f"[CANNOT_CREATE_BEHAVIOR] faceFacs '{b.id}': no action unit "
                f"'{b.attributes.get('au')}' (known: {', '.join(sorted(lexicon.units, key=int))})"
            )
        morphs = dict(unit.morphs)
        side = (b.attributes.get("side") or "BOTH").upper()
        if side != "BOTH":
            keep = "Left" if side == "LEFT" else "Right"
            morphs = {m: w for m, w in morphs.items() if keep in m or ("Left" not in m and "Right" not in m)}
    else:
        morphs = dict(lexicon.find("face", b.attributes.get("lexeme", "")).morphs)
    on = tuple(
        d.MorphTarget(m, min(max(w * amount, body.morph_range(m)[0]), body.morph_range(m)[1]))
        for m, w in morphs.items()
    )
    return on, tuple(d.MorphTarget(m, 0.0) for m in morphs)


COMPILERS = {kind: Compiler(face) for kind in ("faceLexeme", "faceFacs", "faceShift")}
