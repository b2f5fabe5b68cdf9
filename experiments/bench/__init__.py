"""Speed of the simulator: the side-by-side benchmark of ``stigmergy bench`` and the
per-decision timing of policies."""
