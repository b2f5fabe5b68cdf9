"""Figures from stored results: tables of episodes, seed-matched statistics, the factorial
design, team size (scaling) and density."""
