"""The contact probe behind the grasp monitor and the handover squeeze."""

from __future__ import annotations

import mujoco
import numpy as np

import sag_app  # noqa: F401  (environment before mujoco)
from sag_app.sim.contacts import TouchProbe

XML = """
<mujoco>
  <worldbody>
    <body name="bottle"><geom name="b" type="box" size="0.05 0.05 0.1"/></body>
    <body name="pad1" pos="0.059 0 0">
      <freejoint/><geom name="p1" type="sphere" size="0.01"/>
    </body>
    <body name="pad2" pos="-0.059 0 0">
      <freejoint/><geom name="p2" type="sphere" size="0.01"/>
    </body>
    <body name="other" pos="0 0.3 0"><geom name="o" type="box" size="0.05 0.05 0.05"/></body>
  </worldbody>
</mujoco>
"""


def test_probe_needs_every_pad_on_the_body() -> None:
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    gid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("p1", "p2", "b", "o")]
    probe = TouchProbe(model, np.array(gid[:2]), np.array([gid[2]]))
    mujoco.mj_forward(model, data)
    assert data.ncon == 2 and probe(data)
    data.qpos[7:10] = [0.0, 0.3 - 0.059, 0.0]  # pad2 now touches the other body instead
    mujoco.mj_forward(model, data)
    assert data.ncon == 2 and not probe(data)
    data.qpos[7:10] = [-0.5, 0.0, 0.0]  # pad2 touches nothing
    mujoco.mj_forward(model, data)
    assert data.ncon == 1 and not probe(data)


def _touch_reference(geoms: list[int], targets: list[int], pairs: list[list[int]]) -> bool:
    """The probe's definition, spelled out: every geom of ``geoms`` in a pair with a target."""
    return all(
        any((g0 == g and g1 in targets) or (g1 == g and g0 in targets) for g0, g1 in pairs)
        for g in geoms
    )


def test_probe_on_pair_lists_matches_its_definition() -> None:
    """``touches`` (with its fast rejection when no probe geom is in contact) agrees with the
    definition on random contact lists, empty ones included."""
    model = mujoco.MjModel.from_xml_string(XML)
    rng = np.random.default_rng(0)
    for geoms, targets in (([0, 1], [2]), ([1], [2, 3]), ([], [2])):
        probe = TouchProbe(model, np.array(geoms, dtype=np.int64), np.array(targets))
        for _ in range(500):
            n = int(rng.integers(0, 5))
            pairs = rng.integers(0, model.ngeom, size=(n, 2)).tolist()
            assert probe.touches(pairs) == _touch_reference(geoms, targets, pairs), pairs
