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
``audio``           (N,)        int16 mono: what the instance said, from ``time[0]`` (version 2)
``audio_rate``      ()          its samples a second (0: silent)
``format``, ``version``
==================  ==========  ===============================================

A version-1 track (before audio) reads as a silent one.

A scene of several characters is a directory of tracks plus ``scene.json``
(each instance's track file and its placement in the world). Every file is written whole or not
at all (:mod:`embr_kernel.assets.files`); a track is named after its instance, an identifier, and
``scene.json`` may name only files inside its own folder.
"""

from __future__ import annotations

import json
import math
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import attrs
import numpy as np

from embr_kernel.assets import files
from embr_kernel.core.animation import Clip
from embr_kernel.core.audio import mono_samples, wav_bytes
from embr_kernel.core.character import Character
from embr_kernel.core.errors import AssetError
from embr_kernel.core.names import check_instance_name
from embr_kernel.core.placement import Placement
from embr_kernel.core.pose import Channel, Pose, PoseLayout

FORMAT = "embr-pose-track"
VERSION = 2
SCENE_FILE = "scene.json"
#: The largest track read: its file, and its arrays once uncompressed (2 GiB).
MAX_TRACK_BYTES = 2 * 2**30

#: What a track file must hold besides _ARRAYS (a version-1 track has no audio).
_NEEDED = "time parents joint_names morph_names shader_names autonomous_names character character_type".split()
_ARRAYS: dict[str, tuple[str | int, ...]] = {  # name → (trailing shape from the track's sizes)
    "local_rotation": ("J", 4),
    "local_translation": ("J", 3),
    "world_position": ("J", 3),
    "world_rotation": ("J", 4),
    "morph_weights": ("M",),
    "shader_values": ("S",),
    "autonomous_values": ("A",),
}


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
    audio: np.ndarray = attrs.field(factory=lambda: np.zeros(0, np.int16), converter=mono_samples)
    audio_rate: int = 0

    def __attrs_post_init__(self) -> None:
        problems = self._shape_problems()
        if problems:
            raise ValueError("; ".join(problems))

    def _shape_problems(self) -> list[str]:
        sizes = {
            "J": len(self.joint_names),
            "M": len(self.morph_names),
            "S": len(self.shader_names),
            "A": len(self.autonomous_names),
        }
        frames = len(self.time)
        problems = []
        if self.parents.shape != (sizes["J"],):
            problems.append(f"parents has shape {self.parents.shape}, expected ({sizes['J']},)")
        if frames and np.any(np.diff(self.time) <= 0):
            problems.append("time must increase")
        for name, trailing in _ARRAYS.items():
            expected = (frames,) + tuple(sizes[t] if isinstance(t, str) else t for t in trailing)
            if getattr(self, name).shape != expected:
                problems.append(f"{name} has shape {getattr(self, name).shape}, expected {expected}")
        if self.audio is None or (len(self.audio) and not (isinstance(self.audio_rate, int) and self.audio_rate > 0)):
            problems.append(f"audio needs samples and a positive audio_rate, got rate {self.audio_rate!r}")
        return problems

    def with_audio(self, samples: np.ndarray, rate: int) -> PoseTrack:
        """This track with ``samples`` (mono, from its first frame on) at ``rate`` Hz as its audio."""
        return attrs.evolve(self, audio=samples, audio_rate=int(rate) if len(samples) else 0)

    def wav(self) -> bytes | None:
        """The track's audio as a WAV file (None: silent)."""
        return wav_bytes(self.audio, self.audio_rate) if len(self.audio) else None

    # -- building -------------------------------------------------------------------------------
    @classmethod
    def from_poses(
        cls,
        character: Character,
        times: Sequence[float] | np.ndarray,
        poses: Sequence[Pose],
        instance: str | None = None,
    ) -> PoseTrack:
        """A track of ``poses`` (the character's layout) at ``times`` seconds."""
        rotation = np.stack([p.rotation for p in poses])
        translation = np.stack([p.translation for p in poses])
        position, world = character.skeleton.world(rotation, translation)
        layout = character.layout
        return cls(
            np.asarray(times, dtype=float),
            layout.joint_names,
            character.skeleton.parents.copy(),
            rotation,
            translation,
            position,
            world,
            layout.morph_names,
            np.stack([p.morph for p in poses]),
            layout.shader_names,
            np.stack([p.shader for p in poses]),
            layout.autonomous_names,
            np.stack([p.autonomous for p in poses]),
            instance or character.name,
            character.name,
        )

    @classmethod
    def still(
        cls, character: Character, pose: Pose, seconds: float = 0.0, fps: float = 30.0, instance: str | None = None
    ) -> PoseTrack:
        frames = max(1, int(round(seconds * fps)) + 1)
        return cls.from_poses(character, np.arange(frames) / fps, [pose] * frames, instance)

    @classmethod
    def from_clip(cls, character: Character, clip: Clip, fps: float = 30.0, instance: str | None = None) -> PoseTrack:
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
            ours = dict(zip(self.autonomous_names, autonomous.tolist(), strict=True))
            autonomous = np.array([ours.get(n, 0.0) for n in layout.autonomous_names])
        return Pose(
            layout,
            self.local_rotation[frame].copy(),
            self.local_translation[frame].copy(),
            self.morph_weights[frame].copy(),
            self.shader_values[frame].copy(),
            autonomous,
        )

    def check(self, character: Character) -> list[str]:
        """What does not match ``character`` for drawing it: joint, morph and shader names (the
        autonomous parameters are the running behaviours', whichever the engine had)."""
        layout = character.layout
        problems = []
        for label, ours, theirs in (
            ("joints", self.joint_names, layout.joint_names),
            ("morphs", self.morph_names, layout.morph_names),
            ("shader parameters", self.shader_names, layout.shader_names),
        ):
            if tuple(ours) != tuple(theirs):
                missing = sorted(set(theirs) - set(ours))
                extra = sorted(set(ours) - set(theirs))
                detail = "; ".join(
                    part
                    for part in (
                        f"missing {', '.join(missing[:6])}{' …' if len(missing) > 6 else ''}" if missing else "",
                        f"unknown {', '.join(extra[:6])}{' …' if len(extra) > 6 else ''}" if extra else "",
                        "same names, other order" if not missing and not extra else "",
                    )
                    if part
                )
                problems.append(f"{label} differ from character '{character.name}': {detail}")
        if tuple(self.parents) != tuple(character.skeleton.parents):
            problems.append(f"the hierarchy differs from character '{character.name}'")
        return problems

    # -- files ----------------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the track to ``path`` (whatever its suffix), whole or not at all."""
        arrays = {name: getattr(self, name) for name in ("time", "parents", *_ARRAYS, "audio")}
        names = {
            name: np.array(getattr(self, name), dtype=str)
            for name in ("joint_names", "morph_names", "shader_names", "autonomous_names")
        }
        with files.replacing(path) as temporary, open(temporary, "wb") as file:
            np.savez_compressed(
                file,
                **arrays,
                **names,
                character=np.array(self.character),
                character_type=np.array(self.character_type),
                audio_rate=np.array(self.audio_rate),
                format=np.array(FORMAT),
                version=np.array(VERSION),
                allow_pickle=True,  # numpy's default, named so that mypy does not match **arrays against it
            )

    @classmethod
    def load(cls, path: str | Path) -> PoseTrack:
        """A track file: a regular file whose arrays stay within MAX_TRACK_BYTES, checked before reading them."""
        path = Path(path)
        files.check_input(path, MAX_TRACK_BYTES)
        try:
            with zipfile.ZipFile(path) as archive:
                size = sum(member.file_size for member in archive.infolist())
            if size > MAX_TRACK_BYTES:
                raise AssetError(
                    str(path), f"its arrays take {size} bytes uncompressed, more than the limit of {MAX_TRACK_BYTES}"
                )
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError, zipfile.BadZipFile) as error:
            raise AssetError(str(path), f"not a pose track (.npz): {error}") from None
        with data:
            if "format" not in data or str(data["format"]) != FORMAT:
                raise AssetError(str(path), f"not an {FORMAT} file (no 'format' entry saying so)")
            if int(data["version"]) > VERSION:
                raise AssetError(
                    str(path),
                    f"format version {int(data['version'])} is newer than this version of embr reads ({VERSION})",
                )
            missing = [n for n in (*_NEEDED, *_ARRAYS) if n not in data]
            if missing:
                raise AssetError(str(path), f"the track lacks {', '.join(missing)}")
            try:
                return cls(
                    data["time"],
                    tuple(data["joint_names"].tolist()),
                    data["parents"],
                    data["local_rotation"],
                    data["local_translation"],
                    data["world_position"],
                    data["world_rotation"],
                    tuple(data["morph_names"].tolist()),
                    data["morph_weights"],
                    tuple(data["shader_names"].tolist()),
                    data["shader_values"],
                    tuple(data["autonomous_names"].tolist()),
                    data["autonomous_values"],
                    str(data["character"]),
                    str(data["character_type"]),
                    data["audio"] if "audio" in data else np.zeros(0, np.int16),
                    int(data["audio_rate"]) if "audio_rate" in data else 0,
                )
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
        """Write the tracks (``<instance>.npz``) and ``scene.json`` into ``directory`` (made if its
        parent exists), each file whole or not at all."""
        directory = files.check_output(directory, folder=True)
        for track in self.tracks:
            check_instance_name(track.character, f"{directory}: track")
        directory.mkdir(exist_ok=True)
        entries = []
        for track in self.tracks:
            file = f"{track.character}.npz"
            track.save(directory / file)
            p = self.placement(track.character)
            entries.append(
                {"instance": track.character, "track": file, "position": list(p.position), "heading": p.heading}
            )
        files.write_text(
            directory / SCENE_FILE, json.dumps({"format": "embr-scene", "version": 1, "characters": entries}, indent=2)
        )

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """A scene directory (with ``scene.json``, naming only files inside it) or a single track file."""
        path = Path(path)
        if path.is_dir():
            manifest = path / SCENE_FILE
            try:
                data = json.loads(files.read_bytes(manifest))
                entries = data["characters"]
                tracks = tuple(PoseTrack.load(_inside(path, e["track"], manifest)) for e in entries)
                placements = {e["instance"]: _placement(e, manifest) for e in entries}
            except (ValueError, KeyError, TypeError) as error:
                raise AssetError(str(manifest), f"not a readable scene manifest: {error}") from None
            except RecursionError:
                raise AssetError(str(manifest), "not a readable scene manifest: nested too deeply") from None
            return cls(tracks, placements)
        if not path.exists():
            raise AssetError(str(path), "no such track file or scene directory")
        return cls((PoseTrack.load(path),))


def _inside(folder: Path, name: object, manifest: Path) -> Path:
    """``folder / name`` where ``name`` is a file inside ``folder`` (no absolute path, no ``..``,
    no link leading out); an AssetError naming the manifest otherwise."""
    if not isinstance(name, str) or not name:
        raise AssetError(str(manifest), f"a track must be a file name, got {name!r}")
    path = folder / name
    if Path(name).is_absolute() or not path.resolve().is_relative_to(folder.resolve()):
        raise AssetError(
            str(manifest), f"the track '{name}' lies outside the scene's folder; only files inside it are read"
        )
    return path


def _placement(entry: Mapping, manifest: Path) -> Placement:
    """An entry's placement: three finite coordinates and a finite heading."""
    position, heading = entry.get("position", (0, 0, 0)), entry.get("heading", 0.0)
    numbers = [*position, heading] if isinstance(position, (list, tuple)) and len(position) == 3 else []
    if not numbers or not all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in numbers
    ):
        raise AssetError(
            str(manifest),
            f"instance {entry.get('instance')!r}: position must be three finite numbers and heading a finite number",
        )
    x, y, z = (float(x) for x in position)
    return Placement((x, y, z), float(heading))
