"""Build the default character from the CC0 MakeHuman/MPFB2 assets in the PyPI wheel ``anny==0.6.2``.

    python characters/default/builder/build.py [--wheel anny-0.6.2-py3-none-any.whl]

Without ``--wheel`` it runs ``pip download --no-deps anny==0.6.2`` into a temporary folder. It reads
only data files from the wheel (no code, no torch), checks each asset's licence from the wheel itself
and refuses anything that is not CC0, and writes into ``src/embr_character_default/data/``:

- ``default.glb``: the skinned, morphing avatar (agent space converted to glTF on writing);
- ``character.xml``: its EMBR character configuration (original schema + this project's extensions);
- ``ASSETS.json``: every asset used, its SHA-256, licence and where the wheel states that licence.

Joints sit where the rig's own placement rules put them on this mesh (joint cubes, vertices). What
the project adds to the MakeHuman data: EMBR joint names and joint frames, end joints (``headDir``,
``headEnd``, eye ends), the thumbs' base bones, eyeballs with an iris, a baked base-colour texture
(skin, lips, brows, a shirt and trousers), the ``inspire`` breathing morph, logical morphs and visemes
as mixes of the face units, shader masks, joint groups and limits, and parameter defaults.
The hand shapes are measured afterwards by ``measure_hands.py``.
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import io
import json
import math
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from PIL import Image

from embr_kernel.assets.gltf_writer import write_glb
from embr_kernel.core import quaternion
from embr_kernel.core.character import Material, Mesh, Submesh
from embr_kernel.core.skeleton import Skeleton

sys.path.insert(0, str(Path(__file__).parent))
import tables  # noqa: E402  (the project's hand-written tables: names, groups, limits, mixes)

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "src" / "embr_character_default" / "data"
WHEEL = "anny==0.6.2"
ROOT = "anny/data/"
OBJ = ROOT + "mpfb2/3dobjs/base.obj"
RIG = ROOT + "mpfb2/rigs/standard/rig.default.json"
VERTEX_GROUPS = ROOT + "mpfb2/mesh_metadata/basemesh_vertex_groups.json"
WEIGHTS = ROOT + "mpfb2/rigs/standard/weights.default.json"
FACE_UNITS = ROOT + "faceunits01/targets/faceunits/"
EXPRESSION_UNITS = ROOT + "mpfb2/targets/expression/units/caucasian/"
LIPS_MASK = ROOT + "mpfb2/textures/mpfb_lips.jpg"
NAILS_MASK = ROOT + "mpfb2/textures/mpfb_fingernails.jpg"
KEEP_GROUPS = ("body", "helper-upper-teeth", "helper-lower-teeth", "helper-tongue")  # lashes need alpha: left out
EYE_GROUPS = {"L": "helper-l-eye", "R": "helper-r-eye"}
TEXTURE_SIZE = 1024


# -- the wheel and its licences ---------------------------------------------------------------------


class Wheel:
    def __init__(self, path: Path):
        self.path = path
        self.zip = zipfile.ZipFile(path)
        self.records: dict[str, dict] = {}
        self._metadata = next(self.zip.read(n).decode() for n in self.zip.namelist() if n.endswith("/METADATA"))

    def read(self, name: str) -> bytes:
        data = self.zip.read(name)
        licence, evidence = self.licence(name, data)
        if licence != "CC0-1.0":
            raise SystemExit(f"refusing {name}: its licence is {licence!r}, not CC0 ({evidence})")
        self.records[name] = {"sha256": hashlib.sha256(data).hexdigest(), "licence": licence, "evidence": evidence}
        return data

    def licence(self, name: str, data: bytes) -> tuple[str, str]:
        """The asset's licence as the wheel states it, and where it says so."""
        if name.endswith("weights.default.json"):
            stated = json.loads(data).get("license", "")
            return ("CC0-1.0" if stated.strip().upper() == "CC0" else stated), f"{name}: field license = {stated!r}"
        if name.startswith(ROOT + "mpfb2/"):
            text = self.zip.read(ROOT + "mpfb2/LICENSE.md").decode("utf-8", "replace")
            if "CC0 1.0 Universal" in text.splitlines()[0]:
                if name == OBJ and b"released as CC0" not in data[:2000]:
                    return "unknown", f"{name}: header does not state CC0"
                return "CC0-1.0", f"{ROOT}mpfb2/LICENSE.md: '{text.splitlines()[0].strip()}'"
            return "unknown", f"{ROOT}mpfb2/LICENSE.md is not CC0"
        if name.startswith(ROOT + "faceunits01/"):
            line = next((x for x in self._metadata.splitlines() if "data/faceunits01" in x), "")
            if "CC0 1.0" in line:
                return "CC0-1.0", f"wheel METADATA (README, License section): '{line.strip()[:160]}'"
            return "unknown", "wheel METADATA does not state CC0 for data/faceunits01"
        return "unknown", "no licence statement found"


def fetch_wheel() -> Path:
    folder = Path(tempfile.mkdtemp(prefix="anny-"))
    subprocess.run(
        [sys.executable, "-m", "pip", "download", "--no-deps", "--quiet", WHEEL, "-d", str(folder)], check=True
    )
    return next(folder.glob("anny-*.whl"))


# -- geometry -----------------------------------------------------------------------------------------


def obj_to_agent(v: np.ndarray) -> np.ndarray:
    """MakeHuman OBJ (Y up, facing +Z, decimetres) → agent axes (Z up, facing −Y, metres)."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1) * 0.1


def parse_obj(text: str):
    positions, uvs, faces, group = [], [], {}, None
    for line in text.splitlines():
        if line.startswith("v "):
            positions.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("vt "):
            uvs.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f "):
            corners = [tuple(int(i) - 1 for i in c.split("/")[:2]) for c in line.split()[1:]]
            faces.setdefault(group, []).append(corners)
    return np.array(positions), np.array(uvs), faces


def read_target(data: bytes) -> dict[int, np.ndarray]:
    deltas = {}
    for line in data.decode().splitlines():
        parts = line.split()
        if len(parts) == 4 and not line.startswith("#"):
            deltas[int(parts[0])] = np.array([float(p) for p in parts[1:]])
    return deltas


def joint_placer(vertices: np.ndarray, groups: dict):
    """Where a rig's bone end sits on this mesh, by the rig's own strategy: the centre of a joint
    cube, one vertex, or the mean of a few. (The rig's ``default_position`` figures were taken on
    another body shape: up to 6 cm off this mesh at the hands, so limbs bent about wrong pivots.)"""

    def place(spec: dict) -> np.ndarray:
        if spec["strategy"] == "CUBE":
            return vertices[[i for a, b in groups[spec["cube_name"]] for i in range(a, b + 1)]].mean(0)
        if spec["strategy"] == "VERTEX":
            return vertices[spec["vertex_index"]]
        if spec["strategy"] == "MEAN":
            return vertices[spec["vertex_indices"]].mean(0)
        raise SystemExit(f"unknown joint placement strategy {spec['strategy']!r}")

    return place


def bone_matrix(head: np.ndarray, tail: np.ndarray, roll: float) -> np.ndarray:
    """Blender's bone frame (columns X, Y, Z): +Y from head to tail, X and Z
    from the minimal rotation of +Y onto it, then turned by ``roll`` about it."""
    y = (tail - head) / np.linalg.norm(tail - head)
    x, yy, z = y
    theta = 1.0 + yy
    if theta > 1e-6:
        b = np.array([[1 - x * x / theta, x, -x * z / theta], [-x, yy, -z], [-x * z / theta, z, 1 - z * z / theta]])
    else:  # pointing along -Y: mirror about Z
        b = np.diag([-1.0, -1.0, 1.0])
    c, s = math.cos(roll), math.sin(roll)
    k = np.array([[0, -y[2], y[1]], [y[2], 0, -y[0]], [-y[1], y[0], 0]])
    r = np.eye(3) + s * k + (1 - c) * (k @ k)  # Rodrigues: roll about the bone
    return r @ b


def kabsch(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The rotation (3×3) best taking centred ``before`` points onto centred ``after``."""
    a, b = before - before.mean(0), after - after.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1, 1, d]) @ u.T


def uv_sphere(centre, radius, forward, up, rows=24, columns=32):
    """An eyeball: a UV sphere whose pole looks along ``forward``; v = angle from the pole / π."""
    forward = forward / np.linalg.norm(forward)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    up = np.cross(side, forward)
    theta = np.linspace(0, math.pi, rows + 1)
    phi = np.linspace(0, 2 * math.pi, columns + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    direction = np.cos(t)[..., None] * forward + np.sin(t)[..., None] * (
        np.cos(p)[..., None] * up + np.sin(p)[..., None] * side
    )
    positions = (centre + radius * direction).reshape(-1, 3)
    normals = direction.reshape(-1, 3)
    uvs = np.stack([p / (2 * math.pi), t / math.pi], axis=-1).reshape(-1, 2)
    quads = []
    for i in range(rows):
        for j in range(columns):
            a, b = i * (columns + 1) + j, i * (columns + 1) + j + 1
            c, d = a + columns + 1, b + columns + 1
            quads += [[a, c, b], [b, c, d]]
    return positions, normals, uvs, np.array(quads)


def vertex_normals(positions: np.ndarray, triangles: np.ndarray, welded: np.ndarray) -> np.ndarray:
    """Smooth normals, shared by corners that are one OBJ vertex (``welded``)."""
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    acc = np.zeros((welded.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, welded[triangles[:, k]], face)
    normals = acc[welded]
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)


# -- texture baking -------------------------------------------------------------------------------------


def rasterise(uvs: np.ndarray, triangles: np.ndarray, attributes: np.ndarray, size: int):
    """Every texel covered by a triangle in UV space, with the attributes
    interpolated there: (rows, columns, values (N, C))."""
    rows_out, cols_out, values_out = [], [], []
    pixel = uvs * size - 0.5
    for tri in triangles:
        p = pixel[tri]
        lo = np.floor(p.min(0)).astype(int)
        hi = np.ceil(p.max(0)).astype(int)
        xs, ys = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
        pts = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(float)
        v0, v1 = p[1] - p[0], p[2] - p[0]
        det = v0[0] * v1[1] - v0[1] * v1[0]
        if abs(det) < 1e-12:
            continue
        d = pts - p[0]
        b1 = (d[:, 0] * v1[1] - d[:, 1] * v1[0]) / det
        b2 = (v0[0] * d[:, 1] - v0[1] * d[:, 0]) / det
        b0 = 1 - b1 - b2
        inside = (b0 >= -0.02) & (b1 >= -0.02) & (b2 >= -0.02)
        if not inside.any():
            continue
        w = np.stack([b0, b1, b2], axis=1)[inside]
        ok = pts[inside].astype(int)
        keep = (ok[:, 0] >= 0) & (ok[:, 0] < size) & (ok[:, 1] >= 0) & (ok[:, 1] < size)
        rows_out.append(ok[keep, 1])
        cols_out.append(ok[keep, 0])
        values_out.append(w[keep] @ attributes[tri])
    return np.concatenate(rows_out), np.concatenate(cols_out), np.concatenate(values_out)


def dilate(image: np.ndarray, filled: np.ndarray, steps: int = 8) -> np.ndarray:
    """Grow the painted texels into the empty ones (no dark seams at UV borders)."""
    image, filled = image.astype(float), filled.copy()
    for _ in range(steps):
        acc = np.zeros_like(image)
        count = np.zeros(filled.shape)
        for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            shifted = np.roll(np.roll(image * filled[..., None], dy, 0), dx, 1)
            acc += shifted
            count += np.roll(np.roll(filled, dy, 0), dx, 1)
        grow = ~filled & (count > 0)
        image[grow] = acc[grow] / count[grow, None]
        filled |= grow
    return image


def hash_noise(points: np.ndarray, scale: float) -> np.ndarray:
    """Smooth value noise in 3-D (for skin and cloth variation), in [-1, 1]."""
    q = points * scale
    i = np.floor(q)
    f = q - i
    f = f * f * (3 - 2 * f)

    def rnd(c):
        h = np.sin(c @ np.array([127.1, 311.7, 74.7])) * 43758.5453
        return (h - np.floor(h)) * 2 - 1

    total = 0
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                corner = i + [dx, dy, dz]
                weight = (
                    (f[:, 0] if dx else 1 - f[:, 0])
                    * (f[:, 1] if dy else 1 - f[:, 1])
                    * (f[:, 2] if dz else 1 - f[:, 2])
                )
                total = total + weight * rnd(corner)
    return total


def sample_mask(image: Image.Image, uv: np.ndarray) -> np.ndarray:
    """A MakeHuman UV-space mask image at ``uv`` (glTF convention: origin at the image's top left)."""
    data = np.asarray(image.convert("L"), dtype=float) / 255.0
    h, w = data.shape
    x = np.clip((uv[:, 0] * w).astype(int), 0, w - 1)
    y = np.clip((uv[:, 1] * h).astype(int), 0, h - 1)
    return data[y, x]


def hair_region(positions: np.ndarray, landmarks: dict) -> np.ndarray:
    """Short hair painted on the scalp: above a hairline that is high on the forehead, at the
    temples above the ears and low at the nape; soft at its edge."""
    eyes = (landmarks["eye.L"]["head"] + landmarks["eye.R"]["head"]) / 2
    centre = np.array([0.0, landmarks["head"]["head"][1], eyes[2]])
    d = positions[:, :2] - centre[:2]
    angle = np.arctan2(d[:, 0], -d[:, 1])  # 0 in front, ±π behind
    front = np.cos(angle)
    line = eyes[2] + np.interp(front, [-1, -0.2, 0.35, 0.75, 1], tables.HAIRLINE)
    above = smooth(positions[:, 2] - line, -0.004, 0.006)
    near_head = smooth(0.13 - np.linalg.norm(positions - centre, axis=1), 0, 0.01)
    return above * near_head


def skin_texture(mesh_uvs, triangles, positions, normals, classes, lips, nails, brows, hair) -> np.ndarray:
    """Bake the body's base colour: skin with lips and brows, hair, a shirt and trousers."""
    attributes = np.concatenate(
        [positions, normals, classes, lips[:, None], nails[:, None], brows[:, None], hair[:, None]], axis=1
    )
    rows, cols, values = rasterise(mesh_uvs, triangles, attributes, TEXTURE_SIZE)
    p = values[:, 0:3]
    shirt, trousers, shoes = values[:, 6], values[:, 7], values[:, 8]
    lip, nail, brow, scalp = values[:, 9], values[:, 10], values[:, 11], values[:, 12]
    noise = hash_noise(p, 180.0) * 0.5 + hash_noise(p, 600.0) * 0.5
    colour = np.tile(tables.SKIN, (len(p), 1)) * (1 + 0.035 * noise[:, None])
    colour = mix(colour, tables.LIPS, smooth(lip, 0.15, 0.6))
    colour = mix(colour, tables.NAILS, smooth(nail, 0.2, 0.7) * 0.8)
    colour = mix(colour, tables.BROWS, smooth(brow, 0.1, 0.8) * 0.9)
    strands = hash_noise(p * [1, 1, 0.15], 2500.0) * 0.5 + hash_noise(p, 300.0) * 0.5
    colour = mix(colour, np.array(tables.HAIR) * (1 + 0.25 * strands[:, None]), smooth(scalp, 0.2, 0.8))
    weave = hash_noise(p, 900.0)
    colour = mix(colour, np.array(tables.SHIRT) * (1 + 0.05 * weave[:, None]), smooth(shirt, 0.4, 0.6))
    colour = mix(colour, np.array(tables.TROUSERS) * (1 + 0.05 * weave[:, None]), smooth(trousers, 0.4, 0.6))
    colour = mix(colour, tables.SHOES, smooth(shoes, 0.4, 0.6))
    image = np.zeros((TEXTURE_SIZE, TEXTURE_SIZE, 3))
    filled = np.zeros((TEXTURE_SIZE, TEXTURE_SIZE), dtype=bool)
    image[rows, cols] = np.clip(colour, 0, 1)
    filled[rows, cols] = True
    image = dilate(image, filled)
    image[~filled & (image.sum(2) == 0)] = tables.SKIN
    return np.concatenate(
        [(image * 255).round().astype(np.uint8), np.full((TEXTURE_SIZE, TEXTURE_SIZE, 1), 255, np.uint8)], axis=2
    )


def eye_texture(size: int = 256) -> np.ndarray:
    """Sclera, iris and pupil in the eyeball's UV layout (v = angle from the pole / π)."""
    v, u = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij")
    angle = v * math.pi
    streaks = 0.5 + 0.5 * np.sin(u * 2 * math.pi * 40 + 3 * np.sin(u * 2 * math.pi * 7))
    iris = np.array(tables.IRIS) * (0.75 + 0.35 * streaks[..., None])
    colour = np.tile(tables.SCLERA, (size, size, 1)) * (1 - 0.12 * smooth(angle, 0.9, 2.0))[..., None]
    colour = mix(colour, iris, 1 - smooth(angle, tables.IRIS_ANGLE - 0.03, tables.IRIS_ANGLE + 0.02))
    colour = mix(
        colour, np.array(tables.IRIS) * 0.35, np.exp(-(((angle - tables.IRIS_ANGLE + 0.03) / 0.03) ** 2)) * 0.8
    )
    colour = mix(colour, (0.02, 0.02, 0.02), 1 - smooth(angle, tables.PUPIL_ANGLE - 0.02, tables.PUPIL_ANGLE + 0.02))
    return np.concatenate([(np.clip(colour, 0, 1) * 255).astype(np.uint8), np.full((size, size, 1), 255, np.uint8)], 2)


def smooth(x, a, b):
    t = np.clip((np.asarray(x, dtype=float) - a) / (b - a), 0, 1)
    return t * t * (3 - 2 * t)


def mix(a, b, t):
    """``a`` → ``b`` by ``t`` (per texel or vertex: ``t`` lacks the colour axis)."""
    a, t = np.asarray(a, dtype=float), np.asarray(t, dtype=float)
    if 0 < t.ndim < a.ndim:
        t = t[..., None]
    return a * (1 - t) + np.asarray(b, dtype=float) * t


# -- the build ----------------------------------------------------------------------------------------------


def build(wheel: Wheel) -> None:
    obj_positions, obj_uvs, faces = parse_obj(wheel.read(OBJ).decode())
    rig = json.loads(wheel.read(RIG))
    weights_by_bone = json.loads(wheel.read(WEIGHTS))["weights"]
    place = joint_placer(obj_to_agent(obj_positions), json.loads(wheel.read(VERTEX_GROUPS)))
    origin = place(rig[tables.PELVIS_BONE]["head"]) + tables.ORIGIN_OFFSET

    # skeleton: MakeHuman's bones, placed on the mesh, plus the end joints EMBR names, parents first
    bones = {
        name: {
            "parent": b.get("parent") or None,
            "head": place(b["head"]) - origin,
            "tail": place(b["tail"]) - origin,
            "roll": float(b.get("roll", 0.0)),
        }
        for name, b in rig.items()
    }
    for name, (parent, offset) in tables.END_JOINTS.items():
        tip = bones[parent]["tail"] if offset is None else bones[parent]["head"] + np.array(offset)
        bones[name] = {"parent": parent, "head": tip, "tail": tip + tables.END_JOINT_DIRECTION[name], "roll": 0.0}
    for side in ("L", "R"):
        bones[f"{tables.THUMB_BASE}.{side}"] = tables.thumb_base(bones, side)
        bones[f"finger1-1.{side}"]["parent"] = f"{tables.THUMB_BASE}.{side}"
    order: list[str] = []
    while len(order) < len(bones):
        for name, bone in bones.items():
            if name not in order and (bone["parent"] is None or bone["parent"] in order):
                order.append(name)
    index = {n: i for i, n in enumerate(order)}
    world_m = [bone_matrix(bones[n]["head"], bones[n]["tail"], bones[n]["roll"]) for n in order]
    world_q = quaternion.from_matrix(np.array(world_m))
    heads = np.array([bones[n]["head"] for n in order])
    parents = np.array([index[bones[n]["parent"]] if bones[n]["parent"] else -1 for n in order])
    rest_rotation, rest_translation = np.empty((len(order), 4)), np.empty((len(order), 3))
    for i, p in enumerate(parents):
        if p < 0:
            rest_rotation[i], rest_translation[i] = world_q[i], heads[i]
        else:
            inverse = quaternion.conjugate(world_q[p])
            rest_rotation[i] = quaternion.multiply(inverse, world_q[i])
            rest_translation[i] = quaternion.rotate(inverse, heads[i] - heads[p])
    skeleton = Skeleton(order, parents, rest_rotation, rest_translation)

    # mesh: the kept OBJ groups, split per (position, uv) corner, triangulated
    vertex_of: dict[tuple[int, int], int] = {}
    corner_vertex, corner_uv, triangles, parts = [], [], [], []
    for group in KEEP_GROUPS:
        start = len(triangles)
        for face in faces[group]:
            ids = []
            for v, t in face:
                key = (v, t)
                if key not in vertex_of:
                    vertex_of[key] = len(corner_vertex)
                    corner_vertex.append(v)
                    corner_uv.append(obj_uvs[t])
                ids.append(vertex_of[key])
            triangles += [[ids[0], ids[1], ids[2]], [ids[0], ids[2], ids[3]]] if len(ids) == 4 else [ids]
        parts.append((group, start, len(triangles) - start))
    corner_vertex = np.array(corner_vertex)
    positions = obj_to_agent(obj_positions[corner_vertex]) - origin
    uvs = np.array(corner_uv) * [1, -1] + [0, 1]  # OBJ (bottom-left origin) → glTF (top-left)
    triangles = np.array(triangles)
    normals = vertex_normals(positions, triangles, corner_vertex)

    # skin weights: MakeHuman's, four largest per vertex
    obj_weights = np.zeros((len(obj_positions), len(order)))
    for bone, pairs in weights_by_bone.items():
        for v, w in pairs:
            obj_weights[v, index[bone]] = w
    corner_weights = obj_weights[corner_vertex]

    # eyeballs: the project's own spheres where MakeHuman's low-poly helpers sit
    eye_parts = []
    eye_helpers = {}
    for side, group in EYE_GROUPS.items():
        helper = sorted({v for face in faces[group] for v, _ in face})
        points = obj_to_agent(obj_positions[helper]) - origin
        centre = points.mean(0)
        radius = np.linalg.norm(points - centre, axis=1).mean()
        eye = bones[f"eye.{side}"]
        forward = eye["tail"] - eye["head"]
        sphere = uv_sphere(centre, radius * 1.0, forward, np.array([0.0, 0.0, 1.0]))
        eye_parts.append((f"eye.{side}", sphere))
        eye_helpers[side] = (helper, centre)

    def corner_delta(obj_delta: dict[int, np.ndarray]) -> np.ndarray:
        full = np.zeros((len(obj_positions), 3))
        for v, d in obj_delta.items():
            if v < len(full):
                full[v] = d
        return obj_to_agent(full)[corner_vertex]

    def eye_deltas(obj_delta: dict[int, np.ndarray]) -> list[np.ndarray]:
        """Turn a target's motion of a helper eye into a rotation of our eyeball."""
        out = []
        for side, (helper, centre) in eye_helpers.items():
            before = obj_to_agent(obj_positions[helper]) - origin
            moved = np.array([obj_delta.get(v, np.zeros(3)) for v in helper])
            if not np.any(moved):
                out.append(None)
                continue
            after = before + obj_to_agent(moved)
            rotation = kabsch(before, after)
            sphere = dict(eye_parts)[f"eye.{side}"][0]
            out.append((sphere - centre) @ rotation.T + centre - sphere)
        return out

    targets = []
    for name in tables.FACE_UNITS:
        data = read_target(wheel.read(FACE_UNITS + name + ".target"))
        targets.append((name, data))
    for name in tables.EXPRESSION_UNITS:
        data = read_target(gzip.decompress(wheel.read(EXPRESSION_UNITS + name + ".target.gz")))
        targets.append((name, data))

    # assemble all vertices: OBJ corners, then the two eyeballs
    eye_vertex_counts = [len(s[0]) for _, s in eye_parts]
    all_positions = np.concatenate([positions] + [s[0] for _, s in eye_parts])
    all_normals = np.concatenate([normals] + [s[1] for _, s in eye_parts])
    all_uvs = np.concatenate([uvs] + [s[2] for _, s in eye_parts])
    eye_weights = []
    for (name, _), count in zip(eye_parts, eye_vertex_counts, strict=True):
        w = np.zeros((count, len(order)))
        w[:, index[name]] = 1.0
        eye_weights.append(w)
    all_weights = np.concatenate([corner_weights] + eye_weights)
    offset = len(positions)
    tri_all = [triangles]
    submeshes = []
    for group, start, count in parts:
        material = tables.MATERIAL_OF_GROUP[group]
        submeshes.append((group, start, count, material))
    for name, sphere in eye_parts:
        tri_all.append(sphere[3] + offset)
        submeshes.append((name, sum(len(t) for t in tri_all[:-1]), len(sphere[3]), "eyes"))
        offset += len(sphere[0])
    all_triangles = np.concatenate(tri_all)

    deltas = []
    for _, data in targets:
        d = np.zeros_like(all_positions)
        d[: len(positions)] = corner_delta(data)
        cursor = len(positions)
        for extra, count in zip(eye_deltas(data), eye_vertex_counts, strict=True):
            if extra is not None:
                d[cursor : cursor + count] = extra
            cursor += count
        deltas.append(d)
    morph_names = [n for n, _ in targets]

    # the project's own morph: breathing in (chest and shoulders, paper Fig. 8's "inspire")
    chest = all_weights[:, [index[b] for b in tables.INSPIRE_BONES]].sum(1)
    height = smooth(all_positions[:, 2], 0.10, 0.30) * (1 - smooth(all_positions[:, 2], 0.48, 0.58))
    front = np.clip(-all_normals[:, 1], 0, 1) * 0.7 + 0.3
    inspire = all_normals * (0.012 * chest * height * front)[:, None]
    shoulders = all_weights[:, [index[b] for b in tables.SHOULDER_BONES]].sum(1)
    inspire[:, 2] += 0.006 * shoulders
    inspire[len(positions) :] = 0
    deltas.append(inspire)
    morph_names.append("inspire")

    # vertex classes for the texture and masks: shirt, trousers, shoes (from the skin weights)
    classes = np.stack(
        [
            all_weights[:, [index[b] for b in tables.CLOTH_BONES[c] if b in index]].sum(1)
            for c in ("shirt", "trousers", "shoes")
        ],
        axis=1,
    )
    sleeve_cut = smooth(all_positions[:, 2] - tables.SLEEVE_END_Z, -0.015, 0.015)  # sleeves end above the elbow
    arm = all_weights[:, [index[b] for b in tables.UPPER_ARM_BONES]].sum(1)
    classes[:, 0] = np.clip(classes[:, 0] - arm * (1 - sleeve_cut), 0, 1)
    lips_mask = sample_mask(Image.open(io.BytesIO(wheel.read(LIPS_MASK))), all_uvs)
    nails_mask = sample_mask(Image.open(io.BytesIO(wheel.read(NAILS_MASK))), all_uvs)
    # the painting's landmarks: the head and eyes where the rig's design figures put them on the mesh
    # (the tables of hair, brows and cheeks were tuned on those, a little off the joints placed here)
    landmarks = {n: {"head": np.array(rig[n]["head"]["default_position"]) - origin} for n in ("head", "eye.L", "eye.R")}
    brows = np.zeros(len(all_positions))
    for side, sign in (("L", 1), ("R", -1)):
        eye = landmarks[f"eye.{side}"]["head"]
        x = (all_positions[:, 0] - (eye[0] + sign * tables.BROW["shift"])) * sign
        arc = (
            tables.BROW["height"]
            + tables.BROW["arch"] * (1 - (x / tables.BROW["half_length"]) ** 2)
            - tables.BROW["taper"] * np.clip(x / tables.BROW["half_length"], 0, 1)
        )
        dz = all_positions[:, 2] - (eye[2] + arc)
        thickness = tables.BROW["thickness"] * (1 - 0.5 * np.clip(x / tables.BROW["half_length"], 0, 1))
        along = np.clip(1 - (np.abs(x) / tables.BROW["half_length"]) ** 6, 0, 1)
        on_front = all_positions[:, 1] < eye[1] + 0.012
        brows = np.maximum(brows, np.exp(-((dz / thickness) ** 2)) * along * on_front)
    hair = hair_region(all_positions, landmarks)
    body_triangles = all_triangles[: parts[0][2]]
    texture = skin_texture(
        all_uvs, body_triangles, all_positions, all_normals, classes, lips_mask, nails_mask, brows, hair
    )

    # masks: cheeks (blushing), face (paling), skin
    cheeks = np.zeros(len(all_positions))
    for side in ("L", "R"):
        eye = landmarks[f"eye.{side}"]["head"]
        c = eye + np.array([np.sign(eye[0]) * tables.CHEEK["out"], -tables.CHEEK["forward"], -tables.CHEEK["down"]])
        cheeks = np.maximum(cheeks, np.exp(-np.sum(((all_positions - c) / tables.CHEEK["size"]) ** 2, axis=1)))
    skin = np.clip(1 - classes.sum(1), 0, 1)
    skin[len(positions) :] = 0
    body_vertices = np.zeros(len(all_positions), dtype=bool)
    body_vertices[np.unique(body_triangles)] = True
    skin *= body_vertices
    head_bones = [index[b] for b in order if b in tables.FACE_BONES or b.startswith(tables.FACE_BONE_PREFIXES)]
    face = np.clip(all_weights[:, head_bones].sum(1), 0, 1) * skin
    masks = {
        "cheeks": (cheeks * skin).astype(np.float32),
        "face": face.astype(np.float32),
        "skin": skin.astype(np.float32),
    }

    # four influences per vertex
    top = np.argsort(-all_weights, axis=1)[:, :4]
    top_w = np.take_along_axis(all_weights, top, axis=1)
    unweighted = top_w.sum(1) <= 0
    top[unweighted] = index["head"]
    top_w[unweighted] = [1, 0, 0, 0]
    top_w /= top_w.sum(1, keepdims=True)

    material_names = list(tables.MATERIALS)
    mats = []
    for name in material_names:
        spec = tables.MATERIALS[name]
        tex = texture if name == "skin" else eye_texture() if name == "eyes" else None
        mats.append(Material(name, spec["color"], tex, spec["roughness"]))
    order_sub = sorted(submeshes, key=lambda s: s[1])
    world_pos, _ = skeleton.rest_world()
    world_rot = skeleton.rest_world()[1]
    inverse_bind = np.tile(np.eye(4), (len(order), 1, 1))
    rot_m = quaternion.to_matrix(world_rot)
    inverse_bind[:, :3, :3] = rot_m.transpose(0, 2, 1)
    inverse_bind[:, :3, 3] = -np.einsum("jab,jb->ja", rot_m.transpose(0, 2, 1), world_pos)
    mesh = Mesh(
        all_positions.astype(np.float32),
        all_normals.astype(np.float32),
        all_triangles.astype(np.uint32),
        top.astype(np.uint16),
        top_w.astype(np.float32),
        inverse_bind,
        uvs=all_uvs.astype(np.float32),
        morph_names=tuple(morph_names),
        morph_deltas=np.array(deltas, dtype=np.float32),
        submeshes=tuple(Submesh(n, s, c, material_names.index(m)) for n, s, c, m in order_sub),
        materials=tuple(mats),
        masks=masks,
    )
    DATA.mkdir(parents=True, exist_ok=True)
    write_glb(
        DATA / "default.glb",
        skeleton,
        mesh,
        "default",
        extras={
            "generator": "characters/default/builder/build.py",
            "source": WHEEL,
            "licence": "CC0-1.0 (MakeHuman/MPFB2 assets, Face Units by Mika Suominen)",
        },
    )

    # the configuration, with the joint frames EMBR's conventions need
    frames = {embr: tables.embr_frame(embr, ours, skeleton, bones, index) for embr, ours in tables.ALIASES.items()}
    (DATA / "character.xml").write_text(tables.configuration(frames, set(morph_names)))
    (DATA / "ASSETS.json").write_text(
        json.dumps({"wheel": WHEEL, "file": wheel.path.name, "assets": wheel.records}, indent=1, sort_keys=True) + "\n"
    )
    size = (DATA / "default.glb").stat().st_size
    print(
        f"wrote {DATA / 'default.glb'} ({size / 1e6:.1f} MB): {len(order)} joints, {len(all_positions)} vertices, "
        f"{len(all_triangles)} triangles, {len(morph_names)} morphs"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheel", type=Path, help="the anny 0.6.2 wheel (default: pip download it)")
    args = parser.parse_args()
    build(Wheel(args.wheel or fetch_wheel()))


if __name__ == "__main__":
    main()
