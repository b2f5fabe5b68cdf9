"""Policies for the foraging robots: the paper's reactive robot, its pheromone
successor, baselines, and the interface for your own."""

from agents.base import Policy, PrivilegedPolicy
from agents.registry import BUILTINS, make, make_team, register, resolve

__all__ = ["BUILTINS", "Policy", "PrivilegedPolicy", "make", "make_team", "register", "resolve"]
