"""EMBR's 16 visemes on a face's own morphs: viseme → {morph: weight}.

A character may give its own map (``Character.visemes``); otherwise one is found from its morph
names — EMBR's ``Phon*`` themselves, else ARKit's blendshapes (the combinations of the ecosystem
notes' table, by the viseme each EMBR one is), else VRM's mouth presets (``aa ih ou ee oh``, or
VRM 0.x's ``A I U E O``). Only the morphs the face has are kept, so a face with a jaw morph alone
lip-syncs with its jaw.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

VISEMES = (
    "Phonaah", "Phonbigaah", "Phoneh", "Phonee", "Phoni", "Phonoh", "Phonooh,Q", "PhonW",
    "PhonB,M,P", "PhonF,V", "Phonth", "PhonD,S,T", "Phonch,J,sh", "PhonK", "PhonN", "PhonR",
)  # fmt: skip

_STRETCH = ("mouthStretchLeft", "mouthStretchRight")
_PRESS = ("mouthPressLeft", "mouthPressRight")
_UPPER = ("mouthUpperUpLeft", "mouthUpperUpRight")


def _arkit(jaw: float, **more: float) -> dict[str, float]:
    found = {"jawOpen": jaw} if jaw else {}
    for name, weight in more.items():
        for morph in {"stretch": _STRETCH, "press": _PRESS, "upper": _UPPER}.get(name, (name,)):
            found[morph] = weight
    return found


#: ARKit combinations (the visemes sil PP FF TH DD kk CH SS nn RR aa E ih oh ou, starting values).
ARKIT: dict[str, dict[str, float]] = {
    "Phonaah": _arkit(0.6),
    "Phonbigaah": _arkit(0.75),
    "Phoneh": _arkit(0.3, stretch=0.3),
    "Phonee": _arkit(0.2, stretch=0.45),
    "Phoni": _arkit(0.2, stretch=0.45),
    "Phonoh": _arkit(0.4, mouthFunnel=0.6),
    "Phonooh,Q": _arkit(0.15, mouthPucker=0.8),
    "PhonW": _arkit(0.15, mouthPucker=0.8),
    "PhonB,M,P": _arkit(0.0, mouthClose=0.4, press=0.4),  # mouthClose closes what jawOpen opened
    "PhonF,V": _arkit(0.1, mouthRollLower=0.6, upper=0.2),
    "Phonth": _arkit(0.15, tongueOut=0.3),
    "PhonD,S,T": _arkit(0.1, stretch=0.4),
    "Phonch,J,sh": _arkit(0.2, mouthFunnel=0.5),
    "PhonK": _arkit(0.25),
    "PhonN": _arkit(0.2, stretch=0.1),
    "PhonR": _arkit(0.2, mouthPucker=0.4),
}
#: VRM's five mouth presets (``aa ih ou ee oh``): the vowel each EMBR viseme is nearest.
VRM: dict[str, dict[str, float]] = {
    "Phonaah": {"aa": 0.8},
    "Phonbigaah": {"aa": 1.0},
    "Phoneh": {"ee": 0.7},
    "Phonee": {"ih": 0.6},
    "Phoni": {"ih": 0.6},
    "Phonoh": {"oh": 0.8},
    "Phonooh,Q": {"ou": 0.8},
    "PhonW": {"ou": 0.7},
    "PhonB,M,P": {},
    "PhonF,V": {"ih": 0.2},
    "Phonth": {"aa": 0.2},
    "PhonD,S,T": {"ih": 0.3},
    "Phonch,J,sh": {"ou": 0.4},
    "PhonK": {"aa": 0.3},
    "PhonN": {"ih": 0.2},
    "PhonR": {"ou": 0.4},
}
_VRM0 = {"aa": "A", "ih": "I", "ou": "U", "ee": "E", "oh": "O"}


def viseme_map(
    morph_names: Iterable[str], own: Mapping[str, Mapping[str, float]] | None = None
) -> tuple[str, dict[str, dict[str, float]]]:
    """(how it was found — ``own``, ``embr``, ``arkit``, ``vrm`` or ``none`` — and the map) for a
    face with ``morph_names``: each viseme → the face's morphs it moves, with their weights."""
    names = set(morph_names)

    def kept(table: Mapping[str, Mapping[str, float]]) -> dict[str, dict[str, float]]:
        found = {v: {m: w for m, w in moves.items() if m in names and w} for v, moves in table.items()}
        return {v: moves for v, moves in found.items() if moves}

    if own:
        return "own", kept(own)
    for kind, table in (
        ("embr", {v: {v: 1.0} for v in VISEMES}),
        ("arkit", ARKIT),
        ("vrm", VRM),
        ("vrm", {v: {_VRM0[m]: w for m, w in moves.items()} for v, moves in VRM.items()}),
    ):
        found = kept(table)
        if found:
            return kind, found
    return "none", {}


#: How far each viseme opens the jaw (0: closed lips … 1: wide open): ``LIPSYNC:jaw`` says a speech
#: with this alone, on ``Phonaah``.
OPENING = {"Phonaah": 1.0, "Phonbigaah": 1.0, "Phoneh": 0.7, "Phonoh": 0.7, "Phoni": 0.45, "Phonee": 0.45}
OPENING |= {"Phonooh,Q": 0.4, "PhonW": 0.3, "PhonB,M,P": 0.0, "PhonF,V": 0.15, "Phonth": 0.35, "PhonD,S,T": 0.3}
OPENING |= {"Phonch,J,sh": 0.3, "PhonK": 0.4, "PhonN": 0.3, "PhonR": 0.4}
