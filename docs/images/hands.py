"""Regenerates docs/images/hands.png: every hand shape of the default character, one close-up each.

The left arm is held out at shoulder height with the forearm up and the palm forward; each stored
pose ``hands_*`` is put on the hand and drawn by the moderngl renderer, the camera looking at the
palm a little from the thumb's side, placed in the hand's own frame so every shape is seen the same
way. Run from the repository: ``python docs/images/hands.py``.
"""

from pathlib import Path

import numpy as np
from embr_character_default.hands import SHAPES
from embr_character_default.posing import local_rotations
from PIL import Image, ImageDraw

from embr_kernel import Config, Kernel
from embr_kernel.core import quaternion
from embr_kernel.output.renderer import Camera, SceneCharacter

#: The left arm out to the side, the forearm up, the palm forward (EMBR-frame degrees over the rest pose).
ARM = {"lclavicle": (-8, 0, 0), "lhumerus": (56, -90, 0), "lradius": (0, 0, -90)}
#: Where the camera looks from, in the hand's EMBR frame (+X the thumb side, +Y the fingers, +Z the back).
VIEW = np.array([0.35, 0.15, -1.0])
TILE, LABEL, COLUMNS = (150, 150), 18, 13


def main() -> None:
    kernel = Kernel(Config.load(use_working_directory=False, environ={}, overrides=[]))
    character = kernel.characters.get("default").load()
    base = character.rest_pose()
    for j, q in local_rotations(character, ARM, base.rotation).items():
        base.rotation[j] = q
    positions, rotations = character.skeleton.world(base.rotation)
    hand = character.joint("lhand")
    frame = quaternion.to_matrix(quaternion.multiply(rotations[hand], character.embr_frame(hand)))
    centre = positions[hand] + frame @ [0.0, 0.075, -0.01]
    view = frame @ (VIEW / np.linalg.norm(VIEW))
    camera = Camera(centre + 0.4 * view, centre, up=frame[:, 1], fov=30.0)
    session = kernel.renderers.get("moderngl").open(
        [SceneCharacter("Amber", character)], TILE, kernel.options("renderer", "moderngl")
    )
    rows = -(-len(SHAPES) // COLUMNS)
    sheet = Image.new("RGB", (TILE[0] * COLUMNS, (TILE[1] + LABEL) * rows), "white")
    draw = ImageDraw.Draw(sheet)
    try:
        for k, name in enumerate(SHAPES):
            pose = base.copy()
            character.apply(pose, character.pose(name), character.group("lhand").joints)
            x, y = (k % COLUMNS) * TILE[0], (k // COLUMNS) * (TILE[1] + LABEL)
            sheet.paste(Image.fromarray(session.draw([pose], camera)), (x, y + LABEL))
            draw.text((x + 4, y + 3), name, fill="black")
    finally:
        session.close()
    output = Path(__file__).with_name("hands.png")
    sheet.save(output, optimize=True)
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
