"""MuJoCo as a plant: the URDF converted with the same dynamics, behind Plant.

Needs the optional extra: ``pip install -e ".[mujoco]"``. Importing this
package does not import MuJoCo; building a model or a plant does, and says
how to install it when it is missing.
"""

from .convert import (
    BOUND_INERTIA,
    INTEGRATORS,
    dynamics_urdf,
    mujoco_model,
    mujoco_spec,
)
from .coordinates import JointMap
from .plant import MuJoCoPlant

__all__ = [
    "BOUND_INERTIA",
    "INTEGRATORS",
    "JointMap",
    "MuJoCoPlant",
    "dynamics_urdf",
    "mujoco_model",
    "mujoco_spec",
]
