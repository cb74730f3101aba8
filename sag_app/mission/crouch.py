"""A grasp near the floor: the base lowered on its legs instead of pitched (paper III-C extended).

Eq. 14 pitches the base nose down for an object below the shoulder; at its 0.30 rad limit the
wrist point still reaches a grasp height of 0.33 m level (:func:`needs_crouch` is False there).
Lower, pitching turns the whole arm down with the trunk and the wrist's J6 must bend the camera
back up to the object: preparing a can on the floor, J6 reached -2.04 rad of its +-2.09 rad
limit at 0.30 rad of pitch and the can left the image (measured). Lowering the base by
:data:`CROUCH_M` instead, level, keeps the camera's view (J6 -1.1 to -1.8 rad, measured): the
shoulder comes down without turning. The reach is then dipped, up to :data:`CROUCH_DIP_MAX`,
from a walk-in distance chosen for it (:func:`crouch_reach`). The pads close where the
detected point is: seen from above it lies near the object's top (0.11 m for a can's centre
at 0.061 m, measured), which is where a dipped hand can take it; lower, the palm, 4 cm behind
the pads' centre along the dipped approach, would meet the top.

Heights are above the floor (the trunk's height reference is the base z over flat ground).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.control.references import BaseReference
from sag_app.mission.geometry import (
    ARM_FOLD_M,
    ARM_REACH_M,
    DIP_STEP,
    approach_unit,
    clear_of_trunk,
    grasp_dip,
    grasp_distance,
    grasp_pitch,
    rot_y_v,
)
from sag_app.mission.params import MissionParams

FloatArray = NDArray[np.float64]

STAND_HEIGHT_M = BaseReference().height  # the base's height reference standing [m]
#: the base is lowered by this much for a grasp near the floor [m] (0.5 -> 0.36 m, within the
#: knees' range to -2.77 rad; the trunk's collision box 0.15 m above the floor)
CROUCH_M = 0.14
#: the crouched reach may dip this far below the horizontal [rad]
CROUCH_DIP_MAX = math.radians(75.0)
#: the walk-in distances tried for the crouched reach, shoulder to object [m]
_DISTANCES = np.arange(0.30, 0.90, 0.01)


def reachable(obj_h: FloatArray, shoulder_h: FloatArray, pitch: float, wr_to_ee: float,
              dip: float) -> bool:  # fmt: skip
    """Is the grasp of ``obj_h`` dipped ``dip`` [rad] clear of the trunk and within the arm's
    reach from ``shoulder_h`` (both in H, the base pitched ``pitch``)?"""
    wr = obj_h - wr_to_ee * approach_unit(shoulder_h, obj_h, dip)
    reach = float(np.linalg.norm(wr - shoulder_h))
    return clear_of_trunk(wr, pitch) and ARM_FOLD_M <= reach <= ARM_REACH_M


def needs_crouch(z_grasp_m: float, shoulder_b: FloatArray, p: MissionParams) -> bool:
    """Whether a grasp ``z_grasp_m`` above the floor is below what the standing base reaches
    level (the paper's grasp at eq. 14's pitch, walked in to ``grasp_wr_reach``)."""
    z_h = z_grasp_m - STAND_HEIGHT_M
    d = grasp_distance(shoulder_b, z_h, p.wr_to_ee, p.grasp_wr_reach, p.pitch_gain, p.pitch_limit)
    pitch = grasp_pitch(np.array([d, 0.0, z_h - shoulder_b[2]]), p.pitch_gain, p.pitch_limit)
    shoulder = rot_y_v(shoulder_b, pitch)
    obj = np.array([shoulder[0] + d, 0.0, z_h])
    return not reachable(obj, shoulder, pitch, p.wr_to_ee, math.radians(p.grasp_dip_deg))


def crouch_reach(z_grasp_m: float, shoulder_b: FloatArray, wr_to_ee: float) -> float:
    """The shoulder-object distance [m] to walk in to for a level, crouched grasp ``z_grasp_m``
    above the floor: the one from which most dips up to :data:`CROUCH_DIP_MAX` (steps of
    :data:`~sag_app.mission.geometry.DIP_STEP`) reach (the windows are a few cm wide: the
    walk's and the estimate's errors leave the reach a dip that works); the middle of equals.
    0.5 m if none reaches."""
    z_h = z_grasp_m - (STAND_HEIGHT_M - CROUCH_M)
    dips = [k * DIP_STEP for k in range(int(CROUCH_DIP_MAX / DIP_STEP + 1e-9) + 1)]
    counts = np.array([
        sum(reachable(np.array([shoulder_b[0] + d, 0.0, z_h]), shoulder_b, 0.0, wr_to_ee, dip)
            for dip in dips)
        for d in _DISTANCES
    ])  # fmt: skip
    if counts.max() == 0:
        return 0.5
    return float(np.median(_DISTANCES[counts == counts.max()]))


def reach_from_stand(
    z_h: float, x_so: float, shoulder_b: FloatArray, p: MissionParams, crouch: bool
) -> bool:
    """Whether a grasp of an object ``x_so`` [m] (horizontally) from the level shoulder, at
    ``z_h`` [m] in H of the base as it will grasp (crouched by :data:`CROUCH_M`, or at the
    stand height), is reachable at some dip the reach may take (``grasp_dip_deg`` up to
    ``grasp_dip_max_deg``, or :data:`CROUCH_DIP_MAX` crouched): the base level crouched, else
    at eq. 14's pitch for that distance, as the Grasp will pitch it."""
    pitch = 0.0
    if not crouch:
        rel = np.array([x_so, 0.0, z_h - shoulder_b[2]])
        pitch = grasp_pitch(rel, p.pitch_gain, p.pitch_limit)
    shoulder = rot_y_v(shoulder_b, pitch)
    obj = np.array([shoulder_b[0] + x_so, 0.0, z_h])
    lo = math.radians(p.grasp_dip_deg)
    hi = max(lo, CROUCH_DIP_MAX if crouch else math.radians(p.grasp_dip_max_deg))
    dip = grasp_dip(obj, shoulder, pitch, p.wr_to_ee, lo, hi)  # the reach's own choice
    return reachable(obj, shoulder, pitch, p.wr_to_ee, dip)
