"""The closed loop: plant, conditions, integrator, simulate."""

from .batch import BatchRun, simulate_batch
from .conditions import Conditions, PlantConditions, plant_conditions
from .disturbances import PaperDisturbance, Sinusoid, Step, Sum
from .noise import MeasurementNoise
from .plant import Friction, mismatched_model
from .plants import PinocchioPlant, Plant
from .simulation import SimulationResult, simulate

__all__ = [
    "BatchRun",
    "Conditions",
    "Friction",
    "MeasurementNoise",
    "PaperDisturbance",
    "PinocchioPlant",
    "Plant",
    "PlantConditions",
    "SimulationResult",
    "Sinusoid",
    "Step",
    "Sum",
    "mismatched_model",
    "plant_conditions",
    "simulate",
    "simulate_batch",
]
