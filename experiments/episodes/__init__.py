"""One episode and its record: running a world and a team from a seed (per robot, batched
or compiled), the frozen record it leaves and the figures read from it, team specs, seed
streams, the code fingerprints of a record's key, and the interactive play session."""
