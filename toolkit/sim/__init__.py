"""The closed loop: plant, conditions, integrator, simulate."""

from .conditions import Conditions, PlantConditions, plant_conditions
from .disturbances import PaperDisturbance, Sinusoid, Step, Sum
from .noise import MeasurementNoise
from .plant import Friction, mismatched_model
from .simulation import SimulationResult, simulate

__all__ = [
    "Conditions",
    "Friction",
    "MeasurementNoise",
    "PaperDisturbance",
    "PlantConditions",
    "SimulationResult",
    "Sinusoid",
    "Step",
    "Sum",
    "mismatched_model",
    "plant_conditions",
    "simulate",
]
