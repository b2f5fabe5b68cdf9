"""Everything a person sees: the viewer, the heat map, recordings and the keys.

* :mod:`stigmergy.ui.viewer` — the paper's panels as one pygame picture;
* :mod:`stigmergy.ui.heatmap` — pheromone concentrations as colours (pure numpy);
* :mod:`stigmergy.ui.recording` — GIF / MP4 films and PNG stills of the viewer's frames;
* :mod:`stigmergy.ui.controls` — the keys of ``stigmergy play`` and its window loop.

This is the only package that imports pygame, and it does so lazily. What it films
or drives is any object shaped like :class:`~stigmergy.ui.session.PlaySession` (an
episode advanced one step at a time, with robots that can be driven by hand); the
one that runs policies lives with them, outside ``stigmergy``.
"""
