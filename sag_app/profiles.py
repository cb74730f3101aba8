"""Named configurations of the robot (a scenario's top-level ``profile`` key).

The code's defaults are the robot's best configuration (``profile = "sag"``, the default): the
exact feature-Jacobian wrist law, the camera-motion feed-forward, the look-at Search and the
mission behaviours that decide from what the robot senses. ``profile = "paper"`` is the paper's
own laws where the code has them as switches, configuration (a) of ``sag ablation``
(``docs/ablation.md``): eqs. 12-13 on the wrist, no camera-motion or target-motion
feed-forward, each wrist joint's rate clipped on its own, the eq. 7 Search, the image law
throughout the Approach (no look-at after a glimpse). The path and grasp
additions that are not laws (front pan, circle offset, grasp depth, lift, grasp verification
and retries) stay the robot's under both.

A profile is a table merged *under* the scenario's own tables (the scenario's keys win), and
``--set`` overrides win over both (:func:`sag_app.scenario.load_scenario`). Every profile's
settings live here and nowhere else.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from typing import Any


class Profile(enum.Enum):
    """Which named configuration a scenario starts from."""

    SAG = "sag"  # the code's defaults: the robot's best configuration
    PAPER = "paper"  # the paper's laws (eqs. 12-13, no feed-forward, eq. 7 Search, eq. 14)


#: the tables each profile lays under a scenario (keys as in a scenario file)
PROFILE_TABLES: Mapping[Profile, Mapping[str, Any]] = {
    Profile.SAG: {},
    Profile.PAPER: {
        "arm": {
            "ibvs": {
                "law": "paper",
                "compensate_camera_motion": False,
                "target_motion": False,
                "rate_bound": "clip",
            }
        },
        # eq. 14 in full within the standing legs' limit is the default (pitch_gain = 1)
        "mission": {"search_law": "eq7", "approach_look": False, "look_at_the_way": False},
    },
}


def profile_table(profile: Profile) -> dict[str, Any]:
    """A fresh copy of ``profile``'s tables (the caller may modify it)."""
    return _copy(PROFILE_TABLES[profile])


def _copy(table: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _copy(v) if isinstance(v, Mapping) else v for k, v in table.items()}
