"""Pinocchio's (q, v) to MuJoCo's (qpos, qvel) and back, joint by joint.

Joints are matched by name. Revolute and prismatic joints have the same
coordinate in both; a continuous joint is (cos θ, sin θ) in Pinocchio
(nq = 2, nv = 1) and θ in MuJoCo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import URDFLoadError

if TYPE_CHECKING:
    from ..robot.model import URDFRobot


class JointMap:
    """Index maps between a Pinocchio model and its MuJoCo model.

    Args:
        model: The Pinocchio model (its moving joints).
        mj_model: The ``mujoco.MjModel`` of :func:`~toolkit.mujoco.mujoco_model`.

    Raises:
        URDFLoadError: a moving joint missing in MuJoCo, or of another size.
    """

    def __init__(self, model: URDFRobot, mj_model: Any):
        """Match every moving joint by name."""
        qpos: list[int] = []  # one MuJoCo qpos index per Pinocchio joint
        pin_q: list[int] = []  # its first Pinocchio q index
        angle: list[bool] = []  # continuous: (cos, sin) <-> θ
        dof = np.empty(model.nv, dtype=int)
        if mj_model.nv != model.nv:
            raise URDFLoadError(
                f"the MuJoCo model has nv = {mj_model.nv}, Pinocchio's nv = {model.nv}"
            )
        for joint in model.joint_slices():
            if joint.nv == 0:
                continue
            try:
                mj_joint = mj_model.joint(joint.name)
            except KeyError:
                raise URDFLoadError(
                    f"joint '{joint.name}' is not in the MuJoCo model"
                ) from None
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise URDFLoadError(
                    f"joint '{joint.name}' ({joint.kind}) is not a 1-DoF joint"
                )
            qpos.append(int(mj_joint.qposadr[0]))
            pin_q.append(joint.idx_q)
            angle.append(joint.nq == 2)
            dof[joint.idx_v] = int(mj_joint.dofadr[0])
        self.nq = model.nq
        self._mj_nq = int(mj_model.nq)
        self.nv = model.nv
        self._qpos = np.array(qpos, dtype=int)
        self._q = np.array(pin_q, dtype=int)
        self._angle = np.array(angle, dtype=bool)
        self._plain = not self._angle.any()
        self.dof = dof
        """MuJoCo dof index of each Pinocchio velocity index, shape (nv,)."""

    def to_mujoco(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo qpos of a Pinocchio configuration, shape (nq,) -> (MuJoCo nq,)."""
        qpos = np.empty(self._mj_nq)
        if self._plain:
            qpos[self._qpos] = q[self._q]
            return qpos
        for mj, i, angle in zip(self._qpos, self._q, self._angle):
            qpos[mj] = np.arctan2(q[i + 1], q[i]) if angle else q[i]
        return qpos

    def from_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of a MuJoCo qpos, (MuJoCo nq,) -> (nq,)."""
        q = np.empty(self.nq)
        if self._plain:
            q[self._q] = qpos[self._qpos]
            return q
        for mj, i, angle in zip(self._qpos, self._q, self._angle):
            if angle:
                q[i], q[i + 1] = np.cos(qpos[mj]), np.sin(qpos[mj])
            else:
                q[i] = qpos[mj]
        return q
