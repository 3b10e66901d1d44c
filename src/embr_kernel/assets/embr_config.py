"""The EMBR character configuration XML: the original schema, read safely,
plus this project's extensions in their own namespace.

The original elements (``character``, ``jointGroup``/``joint``/``DOF``,
``kinematicProperties``, ``animations``, ``shaderParameter``,
``autonomousParameter``, ``autonomousBehavior``, ``correlationMap``) mean what
they meant to the original engine (see docs/characters.md), with its bugs
left out: every shader parameter is read, a joint without DOFs is locked, and
``kinematicProperties`` assigns solvers.

Extensions, namespace :data:`NAMESPACE` (prefix ``embr`` by convention), as
children of ``<character>``::

    <embr:avatar file="default.glb"/>                 skinned glTF 2.0 (relative paths: to this file)
    <embr:skeleton file="poseNeutral.bvh" frame="0"/>  or only a skeleton: a BVH frame as the rest pose
    <embr:alias name="rhand" joint="wrist.R" frame="x y z w"/>   EMBR joint name → avatar joint,
                                                      frame: rotation from the joint's frame to the original's
    <embr:morph name="ExpSmileOpen" min="0" max="1.51">           logical morph = Σ weight · mesh morph
        <embr:mix morph="mouthSmileLeft" weight="0.8"/> …
    </embr:morph>
    <embr:morph name="inspire"/>                       a morph channel without a mix (skeleton-only)
    <embr:poses directory="hands" frames="embr|rest" scale="1"/>   each BVH file a stored pose (frame 0)
    <embr:clips directory="mocap" frames="rest" reference="tpose" up="Y" scale="0.01"/>   each BVH file a clip
        (both may hold <embr:map from="LeftWrist" to="lhand"/> to map other skeletons' joint names)
    <embr:compound name="breathing">                   the paper's predicates over clips
        <embr:sequential>
            <embr:clip name="inspire"/><embr:reverse><embr:clip name="inspire"/></embr:reverse>
        </embr:sequential>
    </embr:compound>
    <embr:rest pose="neutral"/>                        the stored pose the engine returns to
    <embr:setting name="spatial_scale" value="0.8"/>
    <embr:landmark name="upperLip" vertex="521"/>        a named vertex of the avatar's mesh (tools, tests)

and, on the original elements: ``<jointGroup embr:solver="look-at">`` and
``<shaderParameter embr:min="0" embr:max="1" embr:region="cheeks" embr:glsl="effect.glsl">``.

Parsing is the kernel's safe XML reader (:mod:`embr_kernel.assets.safe_xml`): it never
resolves entities, loads a DTD or touches the network; a document that declares
entities is refused.
"""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from embr_kernel.assets import safe_xml
from embr_kernel.assets.character_spec import (
    BehaviourSpec,
    CharacterSpec,
    CompoundSpec,
    CorrelationSpec,
    DofSpec,
    GroupJointSpec,
    GroupSpec,
    MorphAnimationSpec,
    MorphKeySpec,
    ShaderSpec,
    SkeletalAnimationSpec,
)
from embr_kernel.assets.embr_config_extensions import NAMESPACE, ExtensionElements, element_name
from embr_kernel.core.errors import AssetError

_E = f"{{{NAMESPACE}}}"
#: Largest character configuration read, in bytes.
MAX_BYTES = 16 * 1024 * 1024


def parse_xml(data: bytes, source: str) -> etree._Element:
    """Parse ``data`` with the kernel's safe XML reader: no entities, DTD or network; bounded size."""
    return safe_xml.parse(data, source, max_bytes=MAX_BYTES).root


def read_config(path: str | Path) -> list[CharacterSpec]:
    """Every ``<character>`` of a configuration file."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise AssetError(str(path), f"cannot read: {error.strerror}") from None
    return parse_config(data, str(path), path.parent)


def parse_config(data: bytes, source: str, base: Path = Path(".")) -> list[CharacterSpec]:
    root = parse_xml(data, source)
    reader = _Reader(source, base)
    if root.tag != "characters":
        reader.error(root, f"expected the root element <characters>, got <{element_name(root.tag)}>")
    characters = [reader.character(e) for e in root if e.tag == "character"]
    first: dict[str, int] = {}
    for element in root:
        if element.tag != "character":
            reader.unknown(element, "characters")
        elif element.get("name") in first:
            reader.error(
                element,
                f"character '{element.get('name')}' is defined twice (first on line "
                f"{first[element.get('name')]}): each character needs its own name",
            )
        elif element.get("name") is not None:
            first[element.get("name")] = element.sourceline
    if not characters and not reader.errors:
        reader.error(root, "no <character> element")
    if reader.errors:
        (line, message), *more = reader.errors
        raise AssetError(source, message, line, more)
    return characters


class _Reader(ExtensionElements):
    """Turns elements into specs, collecting every error with its line."""

    def __init__(self, source: str, base: Path):
        self.source, self.base = source, base
        self.errors: list[tuple[int, str]] = []
        self.warnings: list[str] = []

    # -- reporting ----------------------------------------------------------
    def error(self, element, message: str) -> None:
        self.errors.append((element.sourceline, message))

    def warn(self, element, message: str) -> None:
        self.warnings.append(f"{self.source}:{element.sourceline}: warning: {message}")

    def unknown(self, element, parent: str) -> None:
        if not isinstance(element.tag, str):
            return
        if element.tag.startswith(_E):
            self.error(element, f"unknown element <{element_name(element.tag)}> in <{parent}>")
        else:
            self.warn(
                element, f"element <{element_name(element.tag)}> in <{parent}> is not part of the schema; ignored"
            )

    def attr(self, element, name: str, default=None, required: bool = True) -> str | None:
        value = element.get(name)
        if value is None:
            if required and default is None:
                self.error(element, f"<{element_name(element.tag)}> needs the attribute {element_name(name)}")
            return default
        return value.strip()

    def number(self, element, name: str, default: float | None = None) -> float:
        """The attribute as a number; without a default it is required, and a missing one, like a
        malformed one, is reported and reads as 0 (the document then fails to load)."""
        text = self.attr(element, name, None if default is None else str(default), required=default is None)
        if text is None:
            return 0.0
        try:
            return float(text)
        except ValueError:
            self.error(
                element,
                f"attribute {element_name(name)} of <{element_name(element.tag)}> must be a number, got '{text}'",
            )
            return default if default is not None else 0.0

    # -- elements -----------------------------------------------------------
    def character(self, element) -> CharacterSpec:
        self.warnings = []
        name = self.attr(element, "name") or "?"
        fields: dict = {
            "groups": [],
            "solvers": [],
            "animations": [],
            "shaders": [],
            "autonomous": [],
            "behaviours": [],
            "correlations": [],
            "aliases": [],
            "morphs": [],
            "libraries": [],
            "compounds": [],
            "settings": [],
            "landmarks": [],
        }
        up = "Z"
        avatar = rest = skeleton = None
        for child in element:
            tag = child.tag
            if tag == "upVector":
                up = (child.text or "").strip() or "Z"
                if up != "Z":
                    self.error(child, f"upVector '{up}' is not supported; agent space is Z up")
            elif tag == "kinematics":
                self.kinematics(child, fields)
            elif tag == "animations":
                for animation in child:
                    if animation.tag == "animation":
                        self.animation(animation, fields)
                    else:
                        self.unknown(animation, "animations")
                if (child.text or "").strip():
                    self.warn(child, "text inside <animations> (the old schema) is ignored")
            elif tag == "animation":
                self.warn(child, "<animation> outside <animations>; read anyway")
                self.animation(child, fields)
            elif tag == "shaders":
                for parameter in child.iter("shaderParameter"):
                    self.shader(parameter, fields)
            elif tag == "behaviors":
                self.behaviours(child, fields)
            elif tag == _E + "avatar":
                avatar = (self.base / (self.attr(child, "file") or ""), child.sourceline)
            elif tag == _E + "skeleton":
                skeleton = self.skeleton(child)
            elif tag == _E + "alias":
                self.alias(child, fields)
            elif tag == _E + "morph":
                self.morph(child, fields)
            elif tag in (_E + "poses", _E + "clips"):
                self.library(child, fields)
            elif tag == _E + "compound":
                name_ = self.attr(child, "name") or "?"
                parts = [c for c in child if isinstance(c.tag, str)]
                if len(parts) != 1:
                    self.error(child, f"<embr:compound name='{name_}'> needs exactly one child")
                else:
                    fields["compounds"].append(CompoundSpec(name_, self.compound(parts[0]), child.sourceline))
            elif tag == _E + "rest":
                rest = (self.attr(child, "pose") or "", child.sourceline)
            elif tag == _E + "landmark":
                vertex = self.number(child, "vertex")
                if vertex != int(vertex) or vertex < 0:
                    self.error(
                        child, f"attribute vertex of <embr:landmark> must be a vertex index (0, 1, …), got {vertex:g}"
                    )
                fields["landmarks"].append((self.attr(child, "name") or "?", int(vertex), child.sourceline))
            elif tag == _E + "setting":
                fields["settings"].append(
                    (self.attr(child, "name") or "?", self.number(child, "value"), child.sourceline)
                )
            else:
                self.unknown(child, "character")
        if avatar is not None and skeleton is not None:
            self.errors.append(
                (
                    skeleton[2],
                    "a character takes <embr:avatar> or <embr:skeleton>, not both "
                    f"(the avatar on line {avatar[1]} has its own skeleton)",
                )
            )
        return CharacterSpec(
            name,
            self.source,
            element.sourceline,
            up,
            avatar=avatar,
            skeleton=skeleton,
            rest_pose=rest,
            warnings=tuple(self.warnings),
            **{k: tuple(v) for k, v in fields.items()},
        )

    def kinematics(self, element, fields: dict) -> None:
        for child in element:
            if child.tag == "jointGroups":
                for group in child:
                    if group.tag == "jointGroup":
                        fields["groups"].append(self.group(group))
                    else:
                        self.unknown(group, "jointGroups")
            elif child.tag == "kinematicProperties":
                for prop in child:
                    if prop.tag in ("HALStructure", "CCDStructure", "iterativeIKStructure", "swivel"):
                        fields["solvers"].append((prop.tag, self.attr(prop, "ref") or "", prop.sourceline))
                    else:
                        self.unknown(prop, "kinematicProperties")
            elif child.tag == "correlationMap":
                ends = {c.tag: c for c in child if c.tag in ("targetJoint", "sourceJoint")}
                if len(ends) != 2:
                    self.error(child, "<correlationMap> needs a <targetJoint> and a <sourceJoint>")
                    continue
                target, source = (
                    (
                        self.attr(e, "name") or "?",
                        self.attr(e, "type", "") or "",
                        self.number(e, "min"),
                        self.number(e, "max"),
                    )
                    for e in (ends["targetJoint"], ends["sourceJoint"])
                )
                fields["correlations"].append(CorrelationSpec(target, source, child.sourceline))
            else:
                self.unknown(child, "kinematics")

    def group(self, element) -> GroupSpec:
        joints = []
        for container in element:
            if container.tag != "joints":
                self.unknown(container, "jointGroup")
                continue
            for joint in container:
                if joint.tag != "joint":
                    self.unknown(joint, "joints")
                    continue
                dofs = []
                for dof in joint.iter("DOF"):
                    axis = self.attr(dof, "axis") or ""
                    if axis not in ("Xaxis", "Yaxis", "Zaxis"):
                        self.error(dof, f"DOF axis must be Xaxis, Yaxis or Zaxis, got '{axis}'")
                        continue
                    lower, upper = self.number(dof, "lowerLimit"), self.number(dof, "upperLimit")
                    present = dof.get("lowerLimit") is not None and dof.get("upperLimit") is not None
                    if present and lower > upper:  # (a missing limit is reported already)
                        self.error(dof, f"DOF {axis}: lowerLimit {lower} is above upperLimit {upper}")
                    dofs.append(DofSpec(axis[0], lower, upper, self.number(dof, "gain", 1.0), dof.sourceline))
                joints.append(GroupJointSpec(self.attr(joint, "id") or "?", tuple(dofs), joint.sourceline))
        side = element.get("sym")
        if side is not None and side not in ("left", "right"):
            self.warn(element, f"sym='{side}' is neither left nor right; ignored")
            side = None
        return GroupSpec(
            self.attr(element, "id") or "?", side, tuple(joints), element.get(_E + "solver"), element.sourceline
        )

    def animation(self, element, fields: dict) -> None:
        motion, resource = element.find("bvhmotion"), element.find("ressource")
        if motion is None or resource is None:
            self.error(element, "<animation> needs <bvhmotion name=…> and <ressource filepath=…>")
            return
        fields["animations"].append(
            (self.attr(motion, "name") or "?", self.base / (self.attr(resource, "filepath") or ""), element.sourceline)
        )

    def shader(self, element, fields: dict) -> None:
        fields["shaders"].append(
            ShaderSpec(
                self.attr(element, "name") or "?",
                self.number(element, "initialValue", 0.0),
                self.number(element, _E + "min", None) if element.get(_E + "min") else None,
                self.number(element, _E + "max", None) if element.get(_E + "max") else None,
                element.get(_E + "region"),
                element.sourceline,
                self.base / element.get(_E + "glsl") if element.get(_E + "glsl") else None,
            )
        )

    def behaviours(self, element, fields: dict) -> None:
        for child in element:
            if child.tag == "autonomousParameters":
                for parameter in child.iter("autonomousParameter"):
                    fields["autonomous"].append(
                        (
                            self.attr(parameter, "name") or "?",
                            self.number(parameter, "initialValue"),
                            parameter.sourceline,
                        )
                    )
            elif child.tag == "autonomousBehavior":
                morph, skeletal = [], []
                for actuator in child:
                    if actuator.tag == "actuatorMorphAnimation":
                        keys = tuple(
                            MorphKeySpec(
                                self.attr(k, "name") or "?",
                                self.number(k, "relativeKey"),
                                self.number(k, "value"),
                                k.sourceline,
                            )
                            for k in actuator.iter("morphKey")
                        )
                        if not keys:
                            self.error(actuator, "<actuatorMorphAnimation> needs at least one <morphKey>")
                        morph.append(MorphAnimationSpec(self.attr(actuator, "value") or "?", keys, actuator.sourceline))
                    elif actuator.tag == "actuatorSkelAnimation":
                        velocity = (self.attr(actuator, "useVelocity", "False") or "").lower() == "true"
                        skeletal.append(
                            SkeletalAnimationSpec(
                                self.attr(actuator, "animation") or "?",
                                self.attr(actuator, "jointGroup") or "?",
                                velocity,
                                self.attr(actuator, "value") or "?",
                                actuator.sourceline,
                            )
                        )
                    else:
                        self.unknown(actuator, "autonomousBehavior")
                trigger = self.attr(child, "type") or "random"
                if trigger not in ("periodic", "random", "event"):
                    self.warn(child, f"behaviour type '{trigger}' is read as 'random', as the original did")
                    trigger = "random"
                duration = self.number(child, _E + "duration", None) if child.get(_E + "duration") else None
                if duration is not None and duration <= 0:
                    self.error(child, f"embr:duration must be a positive number of milliseconds, not {duration:g}")
                fields["behaviours"].append(
                    BehaviourSpec(
                        self.attr(child, "name") or "?",
                        trigger,
                        self.attr(child, "frequency") or "?",
                        tuple(morph),
                        tuple(skeletal),
                        child.sourceline,
                        duration,
                    )
                )
            else:
                self.unknown(child, "behaviors")
