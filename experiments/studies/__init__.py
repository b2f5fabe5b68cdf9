"""Many episodes: a study's spec (points × replicate seeds), running its episodes on a
local pool or a Dask cluster, the durable store of their records, and replicates added
until a point's median is precise enough."""
