"""``embr ik``: solve targets on a character's rest pose, report what was reached, optionally draw
it (for trying things out, and for checking a character's configuration)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import click
import numpy as np

from embr_kernel.cli import current_kernel
from embr_kernel.core.character import Character
from embr_kernel.core.errors import ConfigError
from embr_kernel.core.pose import Pose
from embr_kernel.plugin_system.hookspecs import hookimpl


def _vector(text: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.split(";" if ";" in text else ",")]
        if len(values) != 3 or not np.all(np.isfinite(values)):
            raise ValueError
    except ValueError:
        raise ConfigError(f"expected x;y;z (metres, agent space), got '{text}'") from None
    return np.array(values)


def _constraint(text: str) -> tuple[str, np.ndarray]:
    group, equals, target = text.partition("=")
    if not equals or not group:
        raise ConfigError(f"expected GROUP=x;y;z (e.g. rarm=-0.3;-0.4;0.4), got '{text}'")
    return group, _vector(target)


def solve_on(
    character: Character,
    rotation: np.ndarray,
    group: str,
    goal: np.ndarray,
    swivel: float | None = None,
    orientation: tuple[str | None, np.ndarray] | None = None,  # (--normal, --direction); no normal: the default
    point: bool = False,
) -> tuple[np.ndarray, str]:
    """Solve one target for ``group`` on local rotations (1, J, 4); returns (rotation, report)."""
    from embr_kernel.core.description import AXES, DEFAULT_NORMAL

    from . import ArmSolver, LookAtSolver, PositionTask, solver_for

    if group not in character.chains and group != "eyes":
        raise ConfigError(
            f"'{group}' is not a kinematic chain of character '{character.name}' "
            f"(chains: {', '.join(sorted(character.chains))})"
        )
    solver = solver_for(character, group)
    if isinstance(solver, ArmSolver):
        orientations = []
        if point:  # point at the target: the hand out along shoulder → target, fingers (its +Y) along it
            at = character.skeleton.world(rotation[0])[0]
            shoulder, elbow, wrist = (at[solver.model.path[p]] for p in (solver.shoulder, solver.elbow, solver.wrist))
            toward = goal - shoulder
            distance = np.linalg.norm(toward)
            if distance < 1e-6:
                raise ConfigError(f"{group}: a target at the shoulder gives no direction to point in")
            reach = 0.97 * (np.linalg.norm(elbow - shoulder) + np.linalg.norm(wrist - elbow))
            orientations = [(np.array([0.0, 1.0, 0.0]), toward[None])]
            goal = shoulder + toward * min(1.0, reach / distance)
        elif orientation is not None:
            normal, direction = orientation
            axis = DEFAULT_NORMAL if normal is None else AXES.get(normal, DEFAULT_NORMAL)
            orientations = [(np.array(axis), direction[None])]
        arm = solver.solve(
            rotation, goal[None], swivel=None if swivel is None else np.array([swivel]), orientations=orientations
        )
        report = f"position error {arm.position_error[0] * 1000:.2f} mm, swivel {arm.swivel[0]:.1f}°" + (
            f", orientation error {np.degrees(arm.orientation_error[0]):.2f}°" if orientations else ""
        )
        return arm.rotation, report
    if isinstance(solver, LookAtSolver) or group.startswith("head"):
        look = (solver if isinstance(solver, LookAtSolver) else LookAtSolver(character, group)).solve(
            rotation, goal[None]
        )
        return look.rotation, f"looks {np.degrees(look.error[0]):.2f}° off the target"
    chain = solver.solve(rotation, [PositionTask(character.chains[group].end_effector, goal[None])])
    return chain.rotation, f"error {chain.error[0] * 1000:.2f} mm after {chain.iterations} iterations"


def solve_targets(
    character: Character,
    constraints: Sequence[str],
    swivel: float | None = None,
    point: bool = False,
    normal: str | None = None,
    direction: str | None = None,
    hands: str | None = None,
    report: Callable[[str], object] = click.echo,
) -> Pose:
    """The work of ``embr ik``: solve ``GROUP=x;y;z`` targets one after another on the rest pose
    (with the stored hand pose ``hands``); each solve is reported as it is made, so what was
    solved is shown even when a later target fails. Returns the solved pose."""
    pose = character.rest_pose()
    if hands:
        character.apply(pose, character.pose(hands))
    rotation = pose.rotation[None]
    orientation = (normal, _vector(direction)) if direction else None
    for group, goal in [_constraint(c) for c in constraints]:
        rotation, line = solve_on(character, rotation, group, goal, swivel, orientation, point)
        report(f"{group}: {line}")
    pose.rotation = rotation[0]
    return pose


@click.command("ik")
@click.argument("constraints", nargs=-1, required=True, metavar="GROUP=x;y;z...")
@click.option("--character", metavar="NAME")
@click.option("--swivel", type=float, help="Swivel angle for the arms, degrees (0: elbows down).")
@click.option("--point", is_flag=True, help="Arms: point at the target (hand out toward it, fingers along).")
@click.option("--normal", default=None, help="With --direction: the wrist's local axis, Xaxis|Yaxis|Zaxis.")
@click.option("--direction", default=None, metavar="x;y;z", help="Where --normal should point.")
@click.option("--hands", default=None, metavar="POSE", help="A stored hand pose to show (e.g. hands_index).")
@click.option("-o", "--output", type=click.Path(), help="Also draw the solved pose to this PNG.")
@click.option("--camera", metavar="PRESET|x,y,z@tx,ty,tz", help="For -o: upper, full, face, or position@target.")
def ik_command(
    constraints: tuple[str, ...],
    character: str | None,
    swivel: float | None,
    point: bool,
    normal: str | None,
    direction: str | None,
    hands: str | None,
    output: str | None,
    camera: str | None,
) -> None:
    """Solve targets (agent space, metres) one after another on the rest pose: an arm's wrist
    (rarm, larm), a chain's end (spine), where a head group or the eyes look (headNeck, eyes).

    Example: embr ik rarm=-0.3;-0.45;0.45 larm=0.35;-0.4;0.3 --point -o pointing.png"""
    loaded = current_kernel().character(character)
    pose = solve_targets(loaded, constraints, swivel, point, normal, direction, hands)
    if output:
        from embr_kernel.cli import draw_still
        from embr_kernel.output.renderer import SceneCharacter

        scene = SceneCharacter(loaded.name, loaded)
        # the path as given: a Path would echo "./x.png" as "x.png"
        draw_still(scene, pose, output, camera=camera)


@hookimpl
def register_commands(cli: click.Group) -> None:
    cli.add_command(ik_command)
