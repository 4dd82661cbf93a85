"""How an imported OpenSim body is drawn: a built-in bone at the body's frame.

OpenSim's own meshes (.vtp) are not read. The shape comes from the body's name (femur_r: a
femur, calcn_r: a calcaneus, anything else: a box); its length reaches the body's farthest joint
(or twice its centre of mass), so the skeleton looks like one. Drawing only: no number here
changes the kinematics.
"""

from __future__ import annotations

import re

import numpy as np

from rigbridge.formats.osim.document import OsimModel
from rigbridge.formats.osim.geometry import MM_PER_M, placement_mm
from rigbridge.formats.osim.names import rigbridge_name
from rigbridge.model import GraphicObject
from rigbridge.preview.shapes import SHAPES

# Width and depth of a drawn bone as fractions of its length (the bundled knee's patella is
# 45 x 20 x 40 mm); other bones are drawn slender.
_PROPORTIONS = {"patella": (0.45, 0.9), "pelvis": (0.8, 1.2), "thorax": (0.6, 0.5), "skull": (0.8, 0.9),
                "hand": (0.45, 0.15), "talus": (0.8, 0.6), "calcaneus": (0.5, 0.4), "toes": (0.8, 0.3)}
_SLENDER = (0.14, 0.14)
_SHAPE_ALIASES = {"calcn": "calcaneus", "torso": "thorax", "head": "skull"}
_SHORTEST_M = 0.03
_THINNEST_MM = 10.0


def shape_for(body: str) -> str:
    """The built-in shape an OpenSim body's name calls for (femur_r -> femur), else a box."""
    stem = re.sub(r"_(r|l|right|left)$", "", body.lower())
    stem = _SHAPE_ALIASES.get(stem, stem)
    return stem if stem in SHAPES else "box"


def bone(model: OsimModel, body: str, frame: np.ndarray) -> GraphicObject:
    """The graphic of OpenSim body ``body``, placed at ``frame`` (4x4, metres) exactly."""
    reach = [np.linalg.norm(j.parent_offset[:3, 3]) for j in model.joints if j.parent_body == body]
    mass_center = model.mass_centers.get(body, np.zeros(3))
    length_mm = max(max(reach, default=0.0), 2.0 * float(np.linalg.norm(mass_center)), _SHORTEST_M) * MM_PER_M
    shape = shape_for(body)
    width, depth = _PROPORTIONS.get(shape, _SLENDER)
    x, y, z = (round(v, 1) for v in (length_mm, max(width * length_mm, _THINNEST_MM),
                                     max(depth * length_mm, _THINNEST_MM)))
    translation_mm, rotation_deg = placement_mm(frame)
    return GraphicObject(rigbridge_name(body), shape=shape, size_mm=(x, y, z), translation_mm=translation_mm,
                         rotation_deg=rotation_deg)
