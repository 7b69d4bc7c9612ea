"""Campaigns: the YAML config, its grid of run specs, the run files (HDF5 store), and the runner
that executes runs with checkpoints, locks, shards and SLURM job arrays. Builds on jamsweep.sim.
"""
