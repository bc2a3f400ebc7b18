"""toolkit.mujoco: the MuJoCo engine against Pinocchio."""
