"""Builds a World in a PyBullet client: the floor, the joists and the clutter, all static."""

from __future__ import annotations

from dataclasses import dataclass

import pybullet as p

from joistbt.world import World

FLOOR_COLOUR = [0.8, 0.75, 0.65, 1.0]
JOIST_COLOUR = [0.72, 0.52, 0.30, 1.0]
CLUTTER_COLOUR = [0.45, 0.5, 0.6, 1.0]


@dataclass(frozen=True)
class BuiltWorld:
    """Body ids of what was built (the floor, one per joist, one per clutter item)."""

    floor: int
    joists: tuple[int, ...]
    clutter: tuple[int, ...]


def build_world(client: object, world: World) -> BuiltWorld:
    """Create the floor plane z = 0, joists as boxes standing on it, and clutter."""
    c = client
    floor = c.createMultiBody(  # type: ignore[attr-defined]
        0, c.createCollisionShape(p.GEOM_PLANE),  # type: ignore[attr-defined]
        c.createVisualShape(p.GEOM_BOX, halfExtents=[15, 15, 0.0005],  # type: ignore[attr-defined]
                            visualFramePosition=[0, 0, -0.0005], rgbaColor=FLOOR_COLOUR))
    c.changeDynamics(floor, -1, lateralFriction=world.friction.floor)  # type: ignore[attr-defined]
    joists = []
    for j in world.joists:
        half = [j.width / 2, j.length / 2, j.height / 2]
        body = c.createMultiBody(  # type: ignore[attr-defined]
            0, c.createCollisionShape(p.GEOM_BOX, halfExtents=half),  # type: ignore[attr-defined]
            c.createVisualShape(p.GEOM_BOX, halfExtents=half,  # type: ignore[attr-defined]
                                rgbaColor=JOIST_COLOUR),
            [j.x, j.y, j.height / 2], p.getQuaternionFromEuler([0, 0, j.yaw]))
        c.changeDynamics(body, -1, lateralFriction=world.friction.joist)  # type: ignore[attr-defined]
        joists.append(body)
    clutter = []
    for item in world.clutter:
        if item.shape == "box":
            half = [s / 2 for s in item.size]
            col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)  # type: ignore[attr-defined]
            vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half,  # type: ignore[attr-defined]
                                      rgbaColor=CLUTTER_COLOUR)
            z = item.size[2] / 2
        else:
            col = c.createCollisionShape(p.GEOM_CYLINDER, radius=item.radius,  # type: ignore[attr-defined]
                                         height=item.height)
            vis = c.createVisualShape(p.GEOM_CYLINDER, radius=item.radius,  # type: ignore[attr-defined]
                                      length=item.height, rgbaColor=CLUTTER_COLOUR)
            z = item.height / 2
        clutter.append(c.createMultiBody(  # type: ignore[attr-defined]
            0, col, vis, [item.x, item.y, z], p.getQuaternionFromEuler([0, 0, item.yaw])))
    return BuiltWorld(floor, tuple(joists), tuple(clutter))
