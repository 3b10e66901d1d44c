"""The project's own elements of a character configuration (namespace ``urn:embr-python:character:1``):
the skeleton without an avatar, joint-name aliases, logical morphs, pose and clip libraries and
compound clips. The reader in :mod:`embr_kernel.assets.embr_config` mixes these in; they use its
``attr``, ``number``, ``error``, ``warn`` and ``unknown``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from embr_kernel.assets.character_spec import AliasSpec, LibrarySpec, MorphSpec

NAMESPACE = "urn:embr-python:character:1"
_E = f"{{{NAMESPACE}}}"


def element_name(tag: str) -> str:
    """``embr:name`` for the project's elements, the plain name for the original's."""
    return "embr:" + tag[len(_E) :] if tag.startswith(_E) else tag


class ExtensionElements:
    """Reads the project's elements into the ``fields`` of a character being read."""

    base: Path

    if TYPE_CHECKING:  # the reader's, which mixes these in (embr_config._Reader)

        def attr(self, element, name: str, default: str | None = None, required: bool = True) -> str | None: ...
        def number(self, element, name: str, default: float | None = None) -> float: ...
        def error(self, element, message: str) -> None: ...
        def unknown(self, element, parent: str) -> None: ...

    def skeleton(self, element) -> tuple[Path, int, int]:
        frame = self.attr(element, "frame", "0") or "0"
        if not frame.isdigit():
            self.error(element, f"attribute frame of <embr:skeleton> must be a frame number (0, 1, …), got '{frame}'")
            frame = "0"
        return self.base / (self.attr(element, "file") or ""), int(frame), element.sourceline

    def alias(self, element, fields: dict) -> None:
        frame = element.get("frame")
        quat = None
        if frame is not None:
            try:
                values = tuple(float(v) for v in frame.split())
            except ValueError:
                values = ()
            if len(values) != 4:
                self.error(element, f"frame must be a quaternion 'x y z w', got '{frame}'")
            else:
                quat = values
        fields["aliases"].append(
            AliasSpec(self.attr(element, "name") or "?", self.attr(element, "joint") or "?", quat, element.sourceline)
        )

    def morph(self, element, fields: dict) -> None:
        components = []
        for mix in element:
            if mix.tag == _E + "mix":
                components.append((self.attr(mix, "morph") or "?", self.number(mix, "weight", 1.0)))
            else:
                self.unknown(mix, "embr:morph")
        fields["morphs"].append(
            MorphSpec(
                self.attr(element, "name") or "?",
                tuple(components),
                self.number(element, "min", 0.0),
                self.number(element, "max", 1.51),
                element.sourceline,
            )
        )

    def library(self, element, fields: dict) -> None:
        kind = element.tag[len(_E) :]
        directory, file = element.get("directory"), element.get("file")
        if (directory is None) == (file is None):
            self.error(element, f"<embr:{kind}> needs either directory= or file=")
            return
        frames = element.get("frames", "embr")
        if frames not in ("embr", "rest"):
            self.error(element, f"frames must be 'embr' or 'rest', got '{frames}'")
        mapping = []
        for child in element:
            if child.tag == _E + "map":
                mapping.append((self.attr(child, "from") or "?", self.attr(child, "to") or "?"))
            else:
                self.unknown(child, f"embr:{kind}")
        up = element.get("up", "Z")
        if up not in ("Y", "Z"):
            self.error(element, f"up must be 'Y' or 'Z', got '{up}'")
        fields["libraries"].append(
            LibrarySpec(
                kind,
                self.base / (directory or file),
                element.get("name"),
                frames,
                self.number(element, "scale", 1.0),
                tuple(mapping),
                element.sourceline,
                up,
                element.get("reference"),
            )
        )

    def compound(self, element) -> tuple:
        tag = element.tag[len(_E) :] if element.tag.startswith(_E) else element.tag
        children = [c for c in element if isinstance(c.tag, str)]
        if tag == "clip":
            return ("clip", self.attr(element, "name") or "?", element.sourceline)
        if tag == "reverse" and len(children) == 1:
            return ("reverse", self.compound(children[0]), element.sourceline)
        if tag in ("sequential", "parallel") and children:
            return (tag, tuple(self.compound(c) for c in children), element.sourceline)
        self.error(
            element,
            f"<{element_name(element.tag)}> is not a compound animation part (expected embr:clip, "
            "embr:sequential or embr:parallel with children, embr:reverse with one child)",
        )
        return ("clip", "?", element.sourceline)
