"""Policies for the foraging robots: the paper's reactive robot, its pheromone
successor, baselines, and the interface for your own."""

from agents.base import Policy, PrivilegedPolicy
from agents.registry import BUILTINS, CONTROLS, VARIANTS, make, make_team, register, resolve

__all__ = [
    "BUILTINS", "CONTROLS", "VARIANTS", "Policy", "PrivilegedPolicy",
    "make", "make_team", "register", "resolve",
]  # fmt: skip
