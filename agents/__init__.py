"""Policies for the foraging robots: the paper's reactive robot, its pheromone
successor, baselines, and the interface for your own."""

from agents.base import Policy, PrivilegedPolicy
from agents.batch import BatchPolicy, OneRobot, PerRobot, as_batch
from agents.compiled_policy import CompiledPolicy
from agents.params import Param
from agents.registry import (
    BUILTINS,
    CONTROLS,
    VARIANTS,
    batched,
    make,
    make_team,
    register,
    resolve,
)

__all__ = [
    "BUILTINS", "CONTROLS", "VARIANTS", "BatchPolicy", "CompiledPolicy", "OneRobot", "Param",
    "PerRobot", "Policy",
    "PrivilegedPolicy", "as_batch", "batched", "make", "make_team", "register", "resolve",
]  # fmt: skip
