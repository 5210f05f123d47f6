"""Frames of the kitchen: the fixed camera of LEXA's and METRA's pixel Kitchen, fast on a CPU."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sb3_fog.envs.rendering import CameraRenderer, import_mujoco

if TYPE_CHECKING:
    import mujoco

#: The root body of the robot arm (the bodies below it are the arm).
_ARM_ROOT_BODY = "panda0_link0"
#: A geom group that MuJoCo's default visual options do not draw (groups 0-2 are drawn).
_HIDDEN_GROUP = 5


@dataclass(frozen=True)
class KitchenView:
    """A fixed free camera: it looks at ``lookat`` from ``distance`` metres, at ``azimuth`` and ``elevation``
    degrees (MuJoCo's ``MjvCamera`` conventions).

    :param lookat: the point looked at (world coordinates).
    :param distance: the camera's distance from it.
    :param azimuth: horizontal angle in degrees.
    :param elevation: vertical angle in degrees (negative: from above).
    """

    lookat: tuple[float, float, float] = (-0.3, 0.5, 2.0)
    distance: float = 1.86
    azimuth: float = 90.0
    elevation: float = -60.0

    def camera(self) -> mujoco.MjvCamera:
        """A new ``mujoco.MjvCamera`` with this view."""
        mujoco = import_mujoco()
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = self.lookat
        camera.distance = self.distance
        camera.azimuth = self.azimuth
        camera.elevation = self.elevation
        return camera


#: The view of LEXA's and METRA's pixel Kitchen: from behind and above the arm, over the stove, with
#: the microwave on the left and the arm large in the frame.
KITCHEN_VIEW = KitchenView()


def _arm_bodies(model: mujoco.MjModel) -> set[int]:
    """The ids of the robot arm's bodies (the subtree of :data:`_ARM_ROOT_BODY`)."""
    root = model.body(_ARM_ROOT_BODY).id
    bodies = {root}
    for body in range(root + 1, model.nbody):  # MuJoCo numbers a body after its parent
        if int(model.body_parentid[body]) in bodies:
            bodies.add(body)
    return bodies


def use_collision_meshes_for_arm(model: mujoco.MjModel) -> None:
    """Draw the arm's collision meshes (~250 triangles per link) instead of its visual meshes (~15,000).

    The arm's visual meshes hold 134,000 of the kitchen's 140,000 visible triangles, and software
    rendering spends its time on them; at 64x64 the convex collision hulls look almost the same and
    render about six times faster. Only drawing changes (geom groups, colours): call it on a copy of
    the model used for rendering alone.

    :param model: the kitchen model to edit in place.
    """
    mujoco = import_mujoco()
    mesh = int(mujoco.mjtGeom.mjGEOM_MESH)
    visual_groups = (0, 1, 2)
    for body in _arm_bodies(model):
        geoms = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == body and int(model.geom_type[g]) == mesh]
        visual = [g for g in geoms if int(model.geom_group[g]) in visual_groups]
        collision = [g for g in geoms if int(model.geom_group[g]) not in visual_groups]
        if not visual or not collision:  # e.g. the fingers: boxes for collision, light meshes to see
            continue
        look = visual[0]  # the collision hulls take the colour of the mesh they stand in for
        shown_group, rgba, material = int(model.geom_group[look]), model.geom_rgba[look].copy(), int(model.geom_matid[look])
        for geom in visual:
            model.geom_group[geom] = _HIDDEN_GROUP
        for geom in collision:
            model.geom_group[geom] = shown_group
            model.geom_rgba[geom] = rgba
            model.geom_matid[geom] = material


class KitchenRenderer(CameraRenderer):
    """Renders RGB frames of the kitchen from a fixed :class:`KitchenView`, fast on a CPU.

    It draws from its own copy of the model, so that its visual settings (see
    :func:`sb3_fog.envs.rendering.make_fast_renderer` and :func:`use_collision_meshes_for_arm`) never
    touch the simulated model; ``render`` and ``close`` are :class:`~sb3_fog.envs.rendering.CameraRenderer`'s.

    :param model: the kitchen model (not changed).
    :param view: the camera.
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param coarse_arm: draw the arm's collision meshes (:func:`use_collision_meshes_for_arm`).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        view: KitchenView = KITCHEN_VIEW,
        width: int = 64,
        height: int = 64,
        coarse_arm: bool = True,
    ) -> None:
        self._model = copy.deepcopy(model)
        if coarse_arm:
            use_collision_meshes_for_arm(self._model)
        super().__init__(self._model, view.camera(), width=width, height=height)


__all__ = ["KITCHEN_VIEW", "KitchenRenderer", "KitchenView", "use_collision_meshes_for_arm"]
