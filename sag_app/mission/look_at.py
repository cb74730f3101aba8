"""Point the eye-in-hand camera at a virtual target while searching (wrist joints only).

The paper tracks an end-effector *position* trajectory with the Cartesian law of eq. 7 while
searching. On our wrist that law is singular whenever the wrist is straight (the end-effector
lies on the J7 axis, so with J6 near zero J5 no longer moves it), and it lets the camera roll.
We steer the same search path with the IBVS machinery instead: the desired camera direction is
a *virtual point* ahead of the wrist, its image features ``[x, y, (R_cb)_zx]`` (eqs. 9-11) are
computed from the kinematics, and the exact feature-Jacobian law of the wrist
(:func:`~sag_app.vision.ibvs.wrist_joint_rates_from_features`) integrated into ``q_wr_d`` is
tracked by the joint impedance of eq. 8 (mode HOLD) — the camera looks where the path says,
upright, and the wrist never meets the singularity.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.control.references import WristMode
from sag_app.robot.model import RobotModel
from sag_app.robot.names import TRUNK_BODY
from sag_app.sim.loop import Handler, Simulation
from sag_app.vision import ibvs
from sag_app.vision.camera_model import R_MJCAM_OPT
from sag_app.vision.wrist_reference import WristLimits, WristReferenceIntegrator

FloatArray = NDArray[np.float64]

MIN_AHEAD_M = 0.05  # a target closer than this along the optical axis is pushed to the edge


class LookAt(Handler):
    """A kinematic look-at servo on the wrist, writing HOLD references at ``rate_hz``.

    Args:
        robot: the robot.
        lam: convergence rate of the virtual features [1/s].
        max_rate: bound on the wrist joint rates [rad/s].
        rate_hz: how often the law is evaluated (the rate is held in between).
    """

    def __init__(
        self, robot: RobotModel, lam: float = 3.0, max_rate: float = 1.2, rate_hz: float = 100.0
    ) -> None:
        ix = robot.index
        self.robot, self.lam, self.rate_hz = robot, lam, rate_hz
        self.target_w: FloatArray | None = None
        self._wrist_q = np.asarray(ix.wrist_q)
        self._wrist_dof = np.asarray(ix.joint_qvel)[np.asarray(ix.wrist_v) - 6]
        self._site = int(ix.site_camera)
        self._trunk = int(mujoco.mj_name2id(robot.mj, mujoco.mjtObj.mjOBJ_BODY, TRUNK_BODY))
        lo = robot.pin.lowerPositionLimit[self._wrist_q]
        hi = robot.pin.upperPositionLimit[self._wrist_q]
        self.integrator = WristReferenceIntegrator(
            WristLimits(tuple(lo), tuple(hi), 0.05, max_rate), np.zeros(3)
        )
        self._jacp = np.zeros((3, robot.mj.nv))
        self._jacr = np.zeros((3, robot.mj.nv))
        self._J = np.zeros((6, 3))
        self._L = np.zeros((3, 6))
        self._qdot = np.zeros(3)
        self._period = 1
        self._needs_reset = True
        self.last_error = np.full(3, np.nan)

    @property
    def active(self) -> bool:
        """Whether a target is set (the servo writes references)."""
        return self.target_w is not None

    def look(self, target_w: FloatArray) -> None:
        """Look at this world point [m] from now on."""
        if self.target_w is None:
            self._needs_reset = True
        self.target_w = np.array(target_w, dtype=float)

    def stop(self) -> None:
        """Stop writing references."""
        self.target_w = None

    def open(self, sim: Simulation) -> None:
        """Derive the evaluation period from the physics step."""
        self._period = max(1, round(1.0 / (self.rate_hz * sim.dt)))

    def after_step(self, sim: Simulation) -> None:
        """Evaluate the law when due, integrate, write ``q_wr_d`` (HOLD)."""
        if self.target_w is None:
            return
        if self._needs_reset:
            self.integrator.reset(sim.data.qpos[self._qpos_adr()])
            self._needs_reset = False
        if sim.tick % self._period == 0:
            self._evaluate(sim)
        q_d = self.integrator.step(self._qdot, sim.dt)
        sim.refs.arm = replace(
            sim.refs.arm,
            wrist_mode=WristMode.HOLD,
            q_wr_d=q_d.copy(),
            qd_wr_d=self.integrator.qdot_d.copy(),
        )

    def _qpos_adr(self) -> NDArray[np.intp]:
        return np.asarray(self.robot.index.joint_qpos)[self._wrist_q - 7]

    def _evaluate(self, sim: Simulation) -> None:
        assert self.target_w is not None
        data = sim.data
        R_wc = data.site_xmat[self._site].reshape(3, 3) @ R_MJCAM_OPT
        p_c = R_wc.T @ (self.target_w - data.site_xpos[self._site])
        R_cb = data.xmat[self._trunk].reshape(3, 3).T @ R_wc
        ahead = max(float(p_c[2]), MIN_AHEAD_M)
        x, y = p_c[0] / ahead, p_c[1] / ahead
        scale = max(1.0, math.hypot(x, y) / 0.8)  # far off-axis: steer at a bounded rate
        e = np.array([x / scale, y / scale, R_cb[2, 0]])
        ibvs.stacked_interaction_matrix(e[0], e[1], max(ahead, 0.3), R_cb, out=self._L)
        mujoco.mj_jacSite(sim.model, data, self._jacp, self._jacr, self._site)
        self._J[:3] = self._jacp[:, self._wrist_dof]
        self._J[3:] = self._jacr[:, self._wrist_dof]
        self._qdot[:] = ibvs.wrist_joint_rates_from_features(e, self._L, self._J, R_wc, self.lam)
        self.last_error = e
