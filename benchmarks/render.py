"""Renderer speed: frames per second at 640×480, headless, with readback, for the default character.

Each frame includes the renderer's whole per-frame work: FK and skinning matrices, morph weights,
drawing and reading the frame back. Prints moderngl (with and without MSAA) and pyvista, and the
ratio to the 5.5 ms measured for a 27k-triangle skinned character on llvmpipe with 2 cores
(../shared/reference/ecosystem.md).

Run: ``python benchmarks/render.py``
"""

from __future__ import annotations

import statistics
import time

from embr_kernel import Kernel
from embr_kernel.output.camera import Camera
from embr_kernel.output.renderer import SceneCharacter

REFERENCE_MS = 5.5
SIZE = (640, 480)


def frame_ms(kernel, renderer: str, options: dict, frames: int = 40) -> float:
    character = kernel.character()
    scene = [SceneCharacter("Amber", character)]
    camera = Camera.preset("upper", [(character, scene[0].placement)])
    session = kernel.renderers.get(renderer).open(scene, SIZE, {**kernel.options("renderer", renderer), **options})
    try:
        poses = [character.rest_pose(), character.rest_pose()]
        poses[1].morph[character.morph("ExpSmileOpen")] = 1.0
        for _ in range(3):
            session.draw([poses[0]], camera)
        times = []
        for i in range(frames):
            start = time.perf_counter()
            session.draw([poses[i % 2]], camera)
            times.append((time.perf_counter() - start) * 1000)
        return statistics.median(times)
    finally:
        session.close()


def main() -> None:
    kernel = Kernel()
    rows = []
    if "moderngl" in kernel.renderers:
        for msaa in (4, 0):
            rows.append(
                (
                    f"moderngl, MSAA {msaa}x" if msaa else "moderngl, no MSAA",
                    frame_ms(kernel, "moderngl", {"msaa": msaa}),
                )
            )
    if "pyvista" in kernel.renderers:
        rows.append(("pyvista", frame_ms(kernel, "pyvista", {}, frames=20)))
    character = kernel.character()
    print(
        f"default character: {character.mesh.vertex_count} vertices, {len(character.mesh.indices)} triangles, "
        f"{SIZE[0]}x{SIZE[1]}, headless with readback"
    )
    print(f"{'renderer':<22} {'ms/frame':>9} {'fps':>7} {'/ 5.5 ms reference':>19}")
    for label, ms in rows:
        print(f"{label:<22} {ms:>9.2f} {1000 / ms:>7.1f} {ms / REFERENCE_MS:>18.2f}×")


if __name__ == "__main__":
    main()
