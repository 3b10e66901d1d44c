"""Regenerates docs/images/power.png: one gesture at POWER −1, 0 and +1, side by side.

The right hand reaches a start pose, strokes up and forward (the nucleus), then retracts. Each row
is one power value; the columns are the same moments of the stroke: where it starts, 40 % and
80 % of the way, its arrival (the overshoot at +1) and 150 ms later. Run from the repository:
``python docs/images/power.py``.
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine, EventLog
from embr_kernel.output.renderer import Camera, SceneCharacter

GESTURE = """BEGIN NUCLEUS
  NUCLEUS_ID:1
  POWER:{power}
END
BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:0
  BEGIN K_POSE
    TIME_POINT:+500
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:rarm
      JOINT:rhand
      TARGET:-0.25;-0.25;0.25
      FEEDBACK_ID:start
    END
  END
  BEGIN K_POSE
    TIME_POINT:+1100
    HOLD:300
    NUCLEUS:1
    BEGIN POSITION_CONSTRAINT
      BODY_GROUP:rarm
      JOINT:rhand
      TARGET:-0.15;-0.4;0.45
      FEEDBACK_ID:stroke
    END
  END
END
"""
SIZE = (240, 240)


def frames(kernel: Kernel, power: float) -> list[np.ndarray]:
    engine = Engine(kernel)
    log = EventLog()
    engine.subscribe(log)
    engine.submit(GESTURE.format(power=power), "power.embr")
    track = engine.bake(None, 60)["Amber"]
    keys = {e.feedback_ids[0]: e.scheduled for e in log.events if e.kind == "key"}
    instance = engine.instance("Amber")
    character = SceneCharacter("Amber", instance.character, instance.spec.placement)
    session = kernel.renderers.get("moderngl").open([character], SIZE, kernel.options("renderer", "moderngl"))
    camera = Camera.parse("-1.5,-1.6,0.75@-0.08,-0.2,0.38", [(character.character, character.placement)])
    start, arrival = keys["start"], keys["stroke"]
    moments = [start, start + 0.4 * (arrival - start), start + 0.8 * (arrival - start), arrival, arrival + 0.15]
    try:
        return [session.draw([track.pose(track.frame_at(t), instance.character.layout)], camera) for t in moments]
    finally:
        session.close()


def main() -> None:
    kernel = Kernel(
        Config.load(
            use_working_directory=False,
            environ={},
            overrides=[
                (f"behaviours.{n}.enabled", False, "docs")
                for n in ("breathing", "idle", "saccades", "gaze", "blinking")
            ],
        )
    )
    rows = [(power, frames(kernel, power)) for power in (-1.0, 0.0, 1.0)]
    label = 70
    sheet = Image.new("RGB", (label + SIZE[0] * 5, SIZE[1] * len(rows)), "white")
    draw = ImageDraw.Draw(sheet)
    for r, (power, images) in enumerate(rows):
        draw.text((10, r * SIZE[1] + SIZE[1] // 2), f"POWER {power:+g}", fill="black")
        for c, image in enumerate(images):
            sheet.paste(Image.fromarray(image), (label + c * SIZE[0], r * SIZE[1]))
    output = Path(__file__).with_name("power.png")
    sheet.save(output)
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
