"""Pose tracks: the engine's frame-by-frame output and the renderers' input.

A :class:`PoseTrack` is one character instance over F frames, saved as an
``.npz`` with these arrays (format ``embr-pose-track``, version 1):

==================  ==========  ===============================================
``time``            (F,)        seconds
``joint_names``     (J,)        the character's joint names
``parents``         (J,)        parent index, -1 for a root
``local_rotation``  (F, J, 4)   quaternions x, y, z, w
``local_translation`` (F, J, 3) metres
``world_position``  (F, J, 3)   agent space
``world_rotation``  (F, J, 4)   agent space
``morph_names``     (M,)        logical (EMBR) morph names
``morph_weights``   (F, M)
``shader_names``    (S,), ``shader_values`` (F, S)
``autonomous_names`` (A,), ``autonomous_values`` (F, A)
``character``       ()          the instance name (``Amber``)
``character_type``  ()          the character package (``default``)
``format``, ``version``
==================  ==========  ===============================================

A scene of several characters is a directory of tracks plus ``scene.json``
(each instance's track file and its placement in the world).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import attrs
import numpy as np

from .character import Character
from .errors import AssetError
from .pose import Channel, Pose, PoseLayout

FORMAT = "embr-pose-track"
VERSION = 1
SCENE_FILE = "scene.json"

_ARRAYS = {  # name → (trailing shape from the track's sizes)
    "local_rotation": ("J", 4), "local_translation": ("J", 3), "world_position": ("J", 3),
    "world_rotation": ("J", 4), "morph_weights": ("M",), "shader_values": ("S",), "autonomous_values": ("A",),
}


@attrs.frozen
class Placement:
    """Where a character instance stands in the world: agent space turned by
    ``heading`` degrees about +Z (0: facing −Y), then moved to ``position``."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    heading: float = 0.0

    def matrix(self) -> np.ndarray:
        """The 4×4 agent-space → world transform."""
        angle = np.radians(self.heading)
        c, s = np.cos(angle), np.sin(angle)
        m = np.eye(4)
        m[:2, :2] = [[c, -s], [s, c]]
        m[:3, 3] = self.position
        return m


@attrs.frozen(eq=False)
class PoseTrack:
    time: np.ndarray
    joint_names: tuple[str, ...]
    parents: np.ndarray
    local_rotation: np.ndarray
    local_translation: np.ndarray
    world_position: np.ndarray
    world_rotation: np.ndarray
    morph_names: tuple[str, ...]
    morph_weights: np.ndarray
    shader_names: tuple[str, ...]
    shader_values: np.ndarray
    autonomous_names: tuple[str, ...]
    autonomous_values: np.ndarray
    character: str
    character_type: str

    def __attrs_post_init__(self) -> None:
        problems = self._shape_problems()
        if problems:
            raise ValueError("; ".join(problems))

    def _shape_problems(self) -> list[str]:
        sizes = {"J": len(self.joint_names), "M": len(self.morph_names), "S": len(self.shader_names),
                 "A": len(self.autonomous_names)}
        frames = len(self.time)
        problems = []
        if self.parents.shape != (sizes["J"],):
            problems.append(f"parents has shape {self.parents.shape}, expected ({sizes['J']},)")
        if frames and np.any(np.diff(self.time) <= 0):
            problems.append("time must increase")
        for name, trailing in _ARRAYS.items():
            expected = (frames,) + tuple(sizes.get(t, t) for t in trailing)
            if getattr(self, name).shape != expected:
                problems.append(f"{name} has shape {getattr(self, name).shape}, expected {expected}")
        return problems

    # -- building -------------------------------------------------------------------------------
    @classmethod
    def from_poses(cls, character: Character, times: Sequence[float], poses: Sequence[Pose],
                   instance: str | None = None) -> PoseTrack:
        """A track of ``poses`` (the character's layout) at ``times`` seconds."""
        rotation = np.stack([p.rotation for p in poses])
        translation = np.stack([p.translation for p in poses])
        position, world = character.skeleton.world(rotation, translation)
        layout = character.layout
        return cls(np.asarray(times, dtype=float), layout.joint_names, character.skeleton.parents.copy(),
                   rotation, translation, position, world, layout.morph_names,
                   np.stack([p.morph for p in poses]), layout.shader_names, np.stack([p.shader for p in poses]),
                   layout.autonomous_names, np.stack([p.autonomous for p in poses]),
                   instance or character.name, character.name)

    @classmethod
    def still(cls, character: Character, pose: Pose, seconds: float = 0.0, fps: float = 30.0,
              instance: str | None = None) -> PoseTrack:
        frames = max(1, int(round(seconds * fps)) + 1)
        return cls.from_poses(character, np.arange(frames) / fps, [pose] * frames, instance)

    @classmethod
    def from_clip(cls, character: Character, clip, fps: float = 30.0, instance: str | None = None) -> PoseTrack:
        """A clip (in the character's joint names) played over the rest pose."""
        frames = max(2, int(round(clip.duration * fps)) + 1)
        times = np.linspace(0.0, clip.duration, frames)
        joints = character.skeleton.indices(clip.joint_names)
        morphs = character.layout.indices(Channel.MORPH, clip.morph_names)
        poses = []
        for t in times:
            pose = character.rest_pose()
            rotation, translation, morph = clip.sample(t)
            pose.rotation[joints] = rotation
            if translation is not None:
                pose.translation[joints] = translation
            pose.morph[morphs] = morph
            poses.append(pose)
        return cls.from_poses(character, times, poses, instance)

    # -- reading ----------------------------------------------------------------------------------
    @property
    def frames(self) -> int:
        return len(self.time)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.frames else 0.0

    @property
    def fps(self) -> float:
        """The track's frame rate (from its median frame step)."""
        return float(1.0 / np.median(np.diff(self.time))) if self.frames > 1 else 30.0

    def frame_at(self, t: float) -> int:
        """The frame shown at ``t`` seconds: the last one at or before it."""
        return int(np.clip(np.searchsorted(self.time, t + 1e-9, side="right") - 1, 0, self.frames - 1))

    def pose(self, frame: int, layout: PoseLayout | None = None) -> Pose:
        """Frame ``frame`` as a pose of ``layout`` (default: the track's own names); autonomous
        parameters the layout names but the track lacks are 0, those it does not name are left out."""
        layout = layout or PoseLayout(self.joint_names, self.morph_names, self.shader_names, self.autonomous_names)
        autonomous = self.autonomous_values[frame].copy()
        if tuple(layout.autonomous_names) != tuple(self.autonomous_names):
            ours = dict(zip(self.autonomous_names, autonomous.tolist()))
            autonomous = np.array([ours.get(n, 0.0) for n in layout.autonomous_names])
        return Pose(layout, self.local_rotation[frame].copy(), self.local_translation[frame].copy(),
                    self.morph_weights[frame].copy(), self.shader_values[frame].copy(), autonomous)

    def check(self, character: Character) -> list[str]:
        """What does not match ``character`` for drawing it: joint, morph and shader names (the
        autonomous parameters are the running behaviours', whichever the engine had)."""
        layout = character.layout
        problems = []
        for label, ours, theirs in (("joints", self.joint_names, layout.joint_names),
                                    ("morphs", self.morph_names, layout.morph_names),
                                    ("shader parameters", self.shader_names, layout.shader_names)):
            if tuple(ours) != tuple(theirs):
                missing = sorted(set(theirs) - set(ours))
                extra = sorted(set(ours) - set(theirs))
                detail = "; ".join(part for part in (
                    f"missing {', '.join(missing[:6])}{' …' if len(missing) > 6 else ''}" if missing else "",
                    f"unknown {', '.join(extra[:6])}{' …' if len(extra) > 6 else ''}" if extra else "",
                    "same names, other order" if not missing and not extra else "") if part)
                problems.append(f"{label} differ from character '{character.name}': {detail}")
        if tuple(self.parents) != tuple(character.skeleton.parents):
            problems.append(f"the hierarchy differs from character '{character.name}'")
        return problems

    # -- files ----------------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        arrays = {name: getattr(self, name) for name in ("time", "parents", *_ARRAYS)}
        names = {name: np.array(getattr(self, name), dtype=str) for name in
                 ("joint_names", "morph_names", "shader_names", "autonomous_names")}
        np.savez_compressed(path, **arrays, **names, character=np.array(self.character),
                            character_type=np.array(self.character_type), format=np.array(FORMAT),
                            version=np.array(VERSION))

    @classmethod
    def load(cls, path: str | Path) -> PoseTrack:
        path = Path(path)
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as error:
            raise AssetError(str(path), f"not a pose track (.npz): {error}") from None
        with data:
            if "format" not in data or str(data["format"]) != FORMAT:
                raise AssetError(str(path), f"not an {FORMAT} file (no 'format' entry saying so)")
            if int(data["version"]) > VERSION:
                raise AssetError(str(path), f"format version {int(data['version'])} is newer than this "
                                            f"version of embr reads ({VERSION})")
            needed = ["time", "parents", "joint_names", "morph_names", "shader_names", "autonomous_names",
                      "character", "character_type", *_ARRAYS]
            missing = [n for n in needed if n not in data]
            if missing:
                raise AssetError(str(path), f"the track lacks {', '.join(missing)}")
            try:
                return cls(data["time"], tuple(data["joint_names"].tolist()), data["parents"],
                           *(data[n] for n in ("local_rotation", "local_translation", "world_position",
                                               "world_rotation")),
                           tuple(data["morph_names"].tolist()), data["morph_weights"],
                           tuple(data["shader_names"].tolist()), data["shader_values"],
                           tuple(data["autonomous_names"].tolist()), data["autonomous_values"],
                           str(data["character"]), str(data["character_type"]))
            except ValueError as error:
                raise AssetError(str(path), f"malformed track: {error}") from None


@attrs.frozen(eq=False)
class Scene:
    """Tracks of several character instances, each with its placement."""

    tracks: tuple[PoseTrack, ...]
    placements: Mapping[str, Placement] = attrs.field(factory=dict)

    def placement(self, instance: str) -> Placement:
        return self.placements.get(instance, Placement())

    @property
    def duration(self) -> float:
        return max(t.duration for t in self.tracks)

    @property
    def fps(self) -> float:
        return max(t.fps for t in self.tracks)

    def save(self, directory: str | Path) -> None:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        entries = []
        for track in self.tracks:
            file = f"{track.character}.npz"
            track.save(directory / file)
            p = self.placement(track.character)
            entries.append({"instance": track.character, "track": file, "position": list(p.position),
                            "heading": p.heading})
        (directory / SCENE_FILE).write_text(json.dumps({"format": "embr-scene", "version": 1,
                                                        "characters": entries}, indent=2))

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """A scene directory (with ``scene.json``) or a single track file."""
        path = Path(path)
        if path.is_dir():
            manifest = path / SCENE_FILE
            try:
                data = json.loads(manifest.read_text())
                entries = data["characters"]
                tracks = tuple(PoseTrack.load(path / e["track"]) for e in entries)
                placements = {e["instance"]: Placement(tuple(e.get("position", (0, 0, 0))), e.get("heading", 0.0))
                              for e in entries}
            except (OSError, ValueError, KeyError, TypeError) as error:
                raise AssetError(str(manifest), f"not a readable scene manifest: {error}") from None
            return cls(tracks, placements)
        if not path.exists():
            raise AssetError(str(path), "no such track file or scene directory")
        return cls((PoseTrack.load(path),))
