"""Phone-set tables: each phone of a set → targets (an EMBR viseme, a weight, an articulatory class).

Tables are TOML data (``tables/<set>.toml``; one per phone set, with per-language overrides under
``[languages.<tag>.phones]``). A symbol not in the table is retried without diacritics and length
marks, then as its letters in sequence (a diphthong is two targets); failing that it is the
neutral mouth, with one warning per symbol and set. A set may be said in another's phones
(``based_on`` and ``[aliases]``: ``arpabet`` and ``x-sampa`` are IPA's).
"""

from __future__ import annotations

import tomllib
import unicodedata
import warnings
from functools import cache
from pathlib import Path

import attrs

from embr_kernel.contracts.speech import PAUSE

TABLES = Path(__file__).parent / "tables"
MARKS = set("ːˑˈˌ-ʰʲʷˠˤ̴") | {"\u02de"}  # length, stress, release and colouring marks
VISEMES = (
    "Phonaah", "Phonbigaah", "Phoneh", "Phonee", "Phoni", "Phonoh", "Phonooh,Q", "PhonW",
    "PhonB,M,P", "PhonF,V", "Phonth", "PhonD,S,T", "Phonch,J,sh", "PhonK", "PhonN", "PhonR",
)  # fmt: skip


class LipsyncWarning(UserWarning):
    """A phoneme without a viseme (the mouth stays neutral for it)."""


@attrs.frozen
class Dominance:
    alpha: float  # strength
    before: float  # decay rate (1/s) before the centre: larger is narrower
    after: float  # and after it
    centre: float  # where in the phone the target peaks (0..1)


@attrs.frozen
class Target:
    viseme: str  # an EMBR viseme, or "" for the neutral mouth
    weight: float
    dominance: Dominance
    pause: bool = False


@attrs.frozen
class PhoneSet:
    name: str
    phones: dict[str, Target]
    languages: dict[str, dict[str, Target]]
    #: A set said in another's phones (``based_on``): each symbol → the base set's symbol(s).
    aliases: dict[str, str] = attrs.field(factory=dict)
    base: PhoneSet | None = None
    case: str | None = None  # "upper": symbols are matched in upper case (ARPAbet)
    identity: bool = False  # a symbol not aliased is tried as the base set's own
    _warned: set[str] = attrs.field(factory=set, eq=False, repr=False)

    def targets(self, symbol: str, language: str | None = None) -> tuple[Target, ...]:
        """The targets ``symbol`` is articulated with (in order), for ``language`` (a tag or None);
        the neutral mouth, with one warning per symbol, where the table has none."""
        found = self.lookup(symbol, language)
        if found is not None:
            return found
        if symbol not in self._warned:
            self._warned.add(symbol)
            warnings.warn(
                f"no viseme for phoneme '{symbol}' ({self.name}): the mouth stays neutral for it",
                LipsyncWarning,
                stacklevel=3,
            )
        table = self.base.phones if self.base is not None else self.phones
        return (table.get(PAUSE) or Target("", 0.0, Dominance(1.0, 12.0, 12.0, 0.5)),)

    def lookup(self, symbol: str, language: str | None = None) -> tuple[Target, ...] | None:
        """The targets of ``symbol``, or None where no rule of the table finds one."""
        if self.base is not None:
            said = self._alias(symbol)
            return None if said is None else self.base.lookup(said, language)
        table = self.phones | self._overrides(language)
        if symbol in table:
            return (table[symbol],)
        bare = "".join(
            c for c in unicodedata.normalize("NFD", symbol) if not unicodedata.combining(c) and c not in MARKS
        )
        if bare in table:
            return (table[bare],)
        letters = tuple(table[c] for c in bare if c in table)
        return letters if bare and len(letters) == len(bare) else None

    def _alias(self, symbol: str) -> str | None:
        key = symbol.strip().upper() if self.case == "upper" else symbol.strip().strip('"%')
        if key in self.aliases:
            return self.aliases[key]
        if self.case == "upper" and key.rstrip("012") in self.aliases:  # stress digits
            return self.aliases[key.rstrip("012")]
        if key.endswith(":") and key[:-1] in self.aliases:  # X-SAMPA's length mark
            return self.aliases[key[:-1]] + "ː"
        return key.replace(":", "ː") if self.identity and key else None

    def _overrides(self, language: str | None) -> dict[str, Target]:
        found: dict[str, Target] = {}
        tag = (language or "").lower()
        parts = tag.split("-")
        for n in range(1, len(parts) + 1):  # "fr" before "fr-be"
            found |= self.languages.get("-".join(parts[:n]), {})
        return found


@cache
def phone_set(name: str) -> PhoneSet:
    """The phone set ``name`` (``tables/<name>.toml``); LookupError naming the known ones."""
    path = TABLES / f"{name}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in TABLES.glob("*.toml")))
        raise LookupError(f"no lip-sync table for phone set '{name}' (known: {known})")
    return read_table(path)


def read_table(path: Path) -> PhoneSet:
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    if "based_on" in data:
        aliases = {str(k): str(v) for k, v in data["aliases"].items()}
        return PhoneSet(
            data.get("phone_set", path.stem),
            {},
            {},
            aliases,
            phone_set(data["based_on"]),
            data.get("case"),
            bool(data.get("identity", False)),
        )
    classes = {k: Dominance(**v) for k, v in data["classes"].items()}

    def phones(entries: dict) -> dict[str, Target]:
        found = {}
        for symbol, (viseme, weight, kind) in entries.items():
            if viseme and viseme not in VISEMES:
                raise ValueError(f"{path.name}: phone '{symbol}': '{viseme}' is not an EMBR viseme")
            found[symbol] = Target(viseme, float(weight), classes[kind], kind == "pause")
        return found

    languages = {tag: phones(v.get("phones", {})) for tag, v in data.get("languages", {}).items()}
    return PhoneSet(data.get("phone_set", path.stem), phones(data["phones"]), languages)
