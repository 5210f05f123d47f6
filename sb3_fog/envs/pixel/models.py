"""Gymnasium's MuJoCo robot models, edited for pixel observations.

:func:`pixel_model_xml` reads one of Gymnasium's model files and changes only what the pixels need:
the floor gets a texture and a matte material (no specular highlight that washes out its colour),
the torso gets a camera that follows the robot's centre of mass, and, for the puppet, a string hangs
the head from an anchor. Everything else (bodies, joints, actuators, options) stays Gymnasium's, so
the physics is that of ``HalfCheetah-v5``, ``Ant-v5`` and ``Humanoid-v5``. The texture is declared
as a flat placeholder; :func:`paint_floor` writes the :class:`~sb3_fog.envs.pixel.floors.Floor`'s
texels into the compiled model before a renderer uploads them.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from sb3_fog.envs.pixel.floors import Floor
from sb3_fog.envs.rendering import import_mujoco

if TYPE_CHECKING:
    import mujoco

#: Names of what :func:`pixel_model_xml` adds (prefixed so that they never clash with Gymnasium's).
FLOOR_TEXTURE = "sb3fog_floor"
CAMERA = "sb3fog_track"
ANCHOR_BODY = "sb3fog_anchor"
ANCHOR_SITE = "sb3fog_anchor"
HEAD_SITE = "sb3fog_head"
STRING_TENDON = "sb3fog_string"


def gymnasium_asset(filename: str) -> Path:
    """The path of one of Gymnasium's MuJoCo model files (found without importing ``mujoco``).

    :param filename: e.g. ``"half_cheetah.xml"``.
    """
    path = Path(str(resources.files("gymnasium") / "envs" / "mujoco" / "assets" / filename))
    if not path.is_file():
        raise FileNotFoundError(f"gymnasium has no MuJoCo asset {filename!r} (looked for {path})")
    return path


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{value:.6g}" for value in values)


@dataclass(frozen=True)
class TrackingCamera:
    """A camera that follows the centre of mass of a body's subtree, looking at it from behind (-y)
    and above, with a fixed orientation in the world (MuJoCo's ``trackcom`` mode).

    Because the orientation is fixed, the floor under the robot changes in the frame as it moves.

    :param distance: distance from the centre of mass, in metres.
    :param elevation: angle above the horizontal, in degrees (0: side view).
    :param fovy: vertical field of view, in degrees.
    :param body: the body whose subtree is tracked (Gymnasium's robots all have a ``torso``).
    """

    distance: float
    elevation: float
    fovy: float = 45.0
    body: str = "torso"

    def __post_init__(self) -> None:
        if self.distance <= 0:
            raise ValueError(f"distance must be > 0, got {self.distance}")
        if not 0.0 <= self.elevation < 90.0:
            raise ValueError(f"elevation must be in [0, 90) degrees, got {self.elevation}")

    def attributes(self) -> dict[str, str]:
        """The MJCF attributes of the ``<camera>`` element."""
        angle = math.radians(self.elevation)
        position = (0.0, -self.distance * math.cos(angle), self.distance * math.sin(angle))
        # x-axis along world x; the camera's up axis tilted so that it looks down at the centre of mass.
        axes = (1.0, 0.0, 0.0, 0.0, math.sin(angle), math.cos(angle))
        return {"name": CAMERA, "mode": "trackcom", "pos": _fmt(position), "xyaxes": _fmt(axes), "fovy": f"{self.fovy:g}"}


@dataclass(frozen=True)
class PuppetString:
    """A string from an anchor above the head to the top of the head. It only pulls, and only when
    stretched to its length (a tendon length limit), so the robot stands on its own legs until it sinks.

    With the defaults the string goes taut when the torso of an upright humanoid sinks below about
    1.18 m (2.2 - 0.74 - 0.28); Gymnasium's humanoid stands with its torso at about 1.3 m and counts as
    fallen below 1.0 m. The anchor is a mocap body; :class:`~sb3_fog.envs.pixel.envs.PixelPuppetEnv`
    keeps it above the head at ``anchor_height`` as the robot walks.

    :param anchor_height: height of the anchor above the floor, in metres.
    :param length: the string's length, in metres.
    :param head_offset: where the string ties on, in the torso's frame (Gymnasium's humanoid head is a
        sphere of radius 0.09 at ``(0, 0, 0.19)``: its top is at 0.28).
    """

    anchor_height: float = 2.2
    length: float = 0.74
    head_offset: tuple[float, float, float] = (0.0, 0.0, 0.28)

    def __post_init__(self) -> None:
        if self.length <= 0 or self.anchor_height <= self.length:
            raise ValueError(
                f"need 0 < length < anchor_height, got length={self.length}, anchor_height={self.anchor_height}"
            )


def _floor_geom(worldbody: ET.Element) -> ET.Element:
    for geom in worldbody.iter("geom"):
        if geom.get("name") == "floor" or geom.get("type") == "plane":
            return geom
    raise ValueError("the model has no floor plane to paint")


def _child(parent: ET.Element, tag: str) -> ET.Element:
    element = parent.find(tag)
    return element if element is not None else ET.SubElement(parent, tag)


def pixel_model_xml(
    asset: str | Path, floor: Floor, camera: TrackingCamera, puppet: PuppetString | None = None
) -> str:
    """The MJCF text of a Gymnasium model with a painted floor, a tracking camera and maybe a string.

    Example::

        >>> from sb3_fog.envs.pixel.floors import CHEETAH_FLOOR
        >>> xml = pixel_model_xml("half_cheetah.xml", CHEETAH_FLOOR, TrackingCamera(distance=3.5, elevation=15))
        >>> "sb3fog_floor" in xml and 'mode="trackcom"' in xml
        True

    :param asset: a file name among Gymnasium's assets, or a path to a model file.
    :param floor: the floor whose texture size and extent to declare (its texels are written later,
        by :func:`paint_floor`).
    :param camera: the camera to add to ``camera.body``.
    :param puppet: a string to hang the torso from, or ``None``.
    :return: the edited model as an XML string.
    """
    path = Path(asset) if Path(asset).is_file() else gymnasium_asset(str(asset))
    root = ET.parse(path).getroot()
    worldbody = root.find("worldbody")
    if worldbody is None:
        raise ValueError(f"{path} has no <worldbody>")

    height, width = floor.texture_shape()
    asset_element = _child(root, "asset")
    ET.SubElement(
        asset_element,
        "texture",
        {"name": FLOOR_TEXTURE, "type": "2d", "builtin": "flat", "width": str(width), "height": str(height), "rgb1": "1 1 1"},
    )
    # Matte on purpose: Gymnasium's floor material is shiny, and a highlight hides the colour under the agent.
    ET.SubElement(
        asset_element,
        "material",
        {"name": FLOOR_TEXTURE, "texture": FLOOR_TEXTURE, "texrepeat": "1 1", "texuniform": "false",
         "specular": "0", "shininess": "0", "reflectance": "0", "emission": "0.3"},
    )
    geom = _floor_geom(worldbody)
    geom.set("material", FLOOR_TEXTURE)
    geom.attrib.pop("rgba", None)  # a geom rgba would tint the texture
    # A plane's third size is the spacing of the quads it is drawn with. The floor is flat, matte and lit
    # by directional lights, so a few big quads look the same as many small ones and render faster
    # (1 m quads cost ~1.4x in software rendering).
    geom.set("size", _fmt((floor.half_size[0], floor.half_size[1], max(floor.half_size))))

    tracked = next((body for body in worldbody.iter("body") if body.get("name") == camera.body), None)
    if tracked is None:
        raise ValueError(f"{path} has no body named {camera.body!r} to track")
    tracked.insert(0, ET.Element("camera", camera.attributes()))

    if puppet is not None:
        ET.SubElement(tracked, "site", {"name": HEAD_SITE, "pos": _fmt(puppet.head_offset), "size": "0.02"})
        anchor = ET.SubElement(
            worldbody, "body", {"name": ANCHOR_BODY, "mocap": "true", "pos": _fmt((0.0, 0.0, puppet.anchor_height))}
        )
        # A site, not a geom: it has no mass (Gymnasium's humanoid reward uses the mass centre) and no contacts.
        ET.SubElement(anchor, "site", {"name": ANCHOR_SITE, "type": "sphere", "size": "0.05", "rgba": "0.9 0.9 0.9 1"})
        string = ET.SubElement(
            _child(root, "tendon"),
            "spatial",
            {"name": STRING_TENDON, "limited": "true", "range": _fmt((0.0, puppet.length)), "width": "0.015",
             "rgba": "0.95 0.95 0.95 1"},
        )
        ET.SubElement(string, "site", {"site": ANCHOR_SITE})
        ET.SubElement(string, "site", {"site": HEAD_SITE})
    return ET.tostring(root, encoding="unicode")


def paint_floor(model: mujoco.MjModel, floor: Floor) -> None:
    """Write ``floor``'s texels into the compiled model's floor texture.

    Call it before a renderer is made for the model: the texture goes to the GPU when the renderer's
    context is created.

    :param model: a model compiled from :func:`pixel_model_xml` with the same floor.
    :param floor: the floor to paint.
    :raises ValueError: when the model has no floor texture of the floor's size.
    """
    mujoco = import_mujoco()
    texture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, FLOOR_TEXTURE)
    if texture_id < 0:
        raise ValueError(f"the model has no texture {FLOOR_TEXTURE!r}: build it with pixel_model_xml")
    texels = floor.texture()
    shape = (int(model.tex_height[texture_id]), int(model.tex_width[texture_id]), int(model.tex_nchannel[texture_id]))
    if texels.shape != shape:
        raise ValueError(f"the floor texture in the model is {shape}, but the floor makes {texels.shape}")
    start = int(model.tex_adr[texture_id])
    model.tex_data[start : start + texels.size] = texels.ravel()


__all__ = ["CAMERA", "FLOOR_TEXTURE", "PuppetString", "TrackingCamera", "gymnasium_asset", "paint_floor", "pixel_model_xml"]
