"""toolkit.task: paths, inverse kinematics and references."""
