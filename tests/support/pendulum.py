"""An analytic 1-DoF pendulum that satisfies RobotModel without Pinocchio."""

import numpy as np

MASS, LENGTH, G0 = 2.0, 0.5, 9.81


class Pendulum:
    """Point mass on a massless rod, q measured from the horizontal."""

    nq = nv = 1
    joint_names = ["hinge"]
    coordinate_joints = ["hinge"]
    frame_names = ["bob"]
    is_vector_space = True
    lower_limits = np.array([-np.inf])
    upper_limits = np.array([np.inf])
    bounded_coordinates = np.array([False])
    effort_limits = np.array([np.inf])

    def neutral(self):
        return np.zeros(1)

    def mass_matrix(self, q):
        return np.array([[MASS * LENGTH**2]])

    def gravity(self, q):
        return np.array([MASS * G0 * LENGTH * np.cos(q[0])])

    def nonlinear_effects(self, q, v):
        return self.gravity(q)

    def inverse_dynamics(self, q, v, a):
        return self.mass_matrix(q) @ a + self.gravity(q)

    def forward_dynamics(self, q, v, tau):
        return (tau - self.gravity(q)) / (MASS * LENGTH**2)

    def integrate(self, q, dq):
        return q + dq

    def difference(self, q0, q1):
        return q1 - q0

    def frame_position(self, q, frame):
        return LENGTH * np.array([np.cos(q[0]), 0.0, np.sin(q[0])])

    def frame_positions(self, q, frame):
        return np.array([self.frame_position(x, frame) for x in q]).reshape(-1, 3)

    def frame_jacobian(self, q, frame):
        return LENGTH * np.array([[-np.sin(q[0])], [0.0], [np.cos(q[0])]])

    def frame_position_jacobian(self, q, frame):
        return self.frame_position(q, frame), self.frame_jacobian(q, frame)

    def frame_jdot_v(self, q, v, frame):
        return -LENGTH * v[0] ** 2 * np.array([np.cos(q[0]), 0.0, np.sin(q[0])])
