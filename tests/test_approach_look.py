"""The Approach's first step after a glimpse: while no frame has shown the object for
``LOOK_AFTER_S``, the camera is pointed at the tracker's estimate by the look-at law; seen
again, the image law takes over."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_grasp_geometry import SHOULDER_B, P, Port, seen, state

from sag_app.control.references import References, WristMode
from sag_app.mission.approach import LOOK_AFTER_S, WristToSearchCircle
from sag_app.mission.context import ArmGeometry, MissionContext


@pytest.mark.parametrize("look", [True, False])  # False: the paper's profile
def test_an_object_unseen_since_its_glimpse_is_looked_at_then_servoed(look: bool) -> None:
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(dataclasses.replace(P, approach_look=look), geometry)
    ctx.state = state(0.0, moving=False)
    where = (2.0, 0.8, 0.7)
    ctx.tracker.update(seen(0.0, where))  # the glimpse
    refs = References()
    leaf = WristToSearchCircle("wrist_toward_object", Port(np.array(where)))  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    modes = []
    for t in (0.05, LOOK_AFTER_S + 0.05, 0.3):
        ctx.state = state(t, moving=False)
        if t == 0.3:
            ctx.tracker.update(seen(0.28, where))  # in view again
        leaf.tick_once()
        modes.append(refs.arm.wrist_mode)
        if refs.arm.wrist_mode is WristMode.LOOK:
            np.testing.assert_allclose(refs.arm.look_w, where)
    second = WristMode.LOOK if look else WristMode.IBVS
    assert modes == [WristMode.IBVS, second, WristMode.IBVS]
