"""The paper's arm as a pure-numpy RobotModel (no Pinocchio): closed forms only.

Written against the RobotModel protocol alone, it proves the protocol is
complete: the IK, the controllers and the simulator run on it unchanged.
World frame as the generated URDF: the arm moves in the x-z plane, the
paper's (X, Y) are world (x, z).
"""

import numpy as np

from tests.support import closed_form as cf


class TwoLink:
    """M, C, G, FK and Jacobians of eq. (13) in closed form."""

    nq = nv = 2
    joint_names = ["joint1", "joint2"]
    coordinate_joints = ["joint1", "joint2"]
    frame_names = ["end_effector"]
    is_vector_space = True
    lower_limits = np.array([-np.pi, -np.pi])
    upper_limits = np.array([np.pi, np.pi])
    bounded_coordinates = np.array([True, True])
    effort_limits = np.array([np.inf, np.inf])

    def neutral(self):
        return np.zeros(2)

    def mass_matrix(self, q):
        return cf.mass_matrix(q)

    def gravity(self, q):
        return cf.gravity(q)

    def nonlinear_effects(self, q, v):
        return cf.coriolis_matrix(q, v) @ v + cf.gravity(q)

    def inverse_dynamics(self, q, v, a):
        return cf.mass_matrix(q) @ a + self.nonlinear_effects(q, v)

    def forward_dynamics(self, q, v, tau):
        return np.linalg.solve(cf.mass_matrix(q), tau - self.nonlinear_effects(q, v))

    def integrate(self, q, dq):
        return q + dq

    def difference(self, q0, q1):
        return q1 - q0

    def frame_position(self, q, frame):
        x, y = cf.fk(q)
        return np.array([x, 0.0, y])

    def frame_positions(self, q, frame):
        return np.array([self.frame_position(x, frame) for x in q]).reshape(-1, 3)

    def frame_jacobian(self, q, frame):
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        jx = [-cf.R1 * s1 - cf.R2 * s12, -cf.R2 * s12]
        jz = [cf.R1 * c1 + cf.R2 * c12, cf.R2 * c12]
        return np.array([jx, [0.0, 0.0], jz])

    def frame_position_jacobian(self, q, frame):
        return self.frame_position(q, frame), self.frame_jacobian(q, frame)

    def frame_jdot_v(self, q, v, frame):
        w1, w12 = v[0], v[0] + v[1]
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        x = -cf.R1 * c1 * w1**2 - cf.R2 * c12 * w12**2
        z = -cf.R1 * s1 * w1**2 - cf.R2 * s12 * w12**2
        return np.array([x, 0.0, z])
