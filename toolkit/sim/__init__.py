"""The closed loop: plants, conditions, integrators, simulate."""

from .batch import BatchRun, RunInputs, simulate_batch
from .conditions import (
    Conditions,
    LoopConditions,
    PlantConditions,
    loop_conditions,
    plant_conditions,
)
from .disturbances import PaperDisturbance, Sinusoid, Step, Sum
from .friction import Friction
from .noise import MeasurementNoise
from .plants import PinocchioPlant, Plant
from .sensing import Sensing
from .simulation import SimulationResult, simulate

__all__ = [
    "BatchRun",
    "Conditions",
    "Friction",
    "LoopConditions",
    "MeasurementNoise",
    "PaperDisturbance",
    "PinocchioPlant",
    "Plant",
    "PlantConditions",
    "RunInputs",
    "Sensing",
    "SimulationResult",
    "Sinusoid",
    "Step",
    "Sum",
    "loop_conditions",
    "plant_conditions",
    "simulate",
    "simulate_batch",
]
