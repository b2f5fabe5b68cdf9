"""The built-in robots' rules, compiled: one robot's decision over its named record.

:mod:`~agents.rules.state` names every field of a robot's record;
:mod:`~agents.rules.memory` holds its cells, lists and loop watchdog;
:mod:`~agents.rules.navigation`, :mod:`~agents.rules.sweep` and
:mod:`~agents.rules.thermal` the moves, the S-shaped sweep and the heat rules;
:mod:`~agents.rules.reactive` the reactive robot's decision and its default hooks;
:mod:`~agents.rules.stigmergic` the pheromone hooks; :mod:`~agents.rules.compiler` the
rule decorator and ``Hooks``.
"""
