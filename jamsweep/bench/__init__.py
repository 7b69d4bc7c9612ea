"""Benchmarks of jamsweep itself: run time against error (accuracy) and the time step against
numerical stability. They run campaigns (jamsweep.campaign) and reduce them (jamsweep.analysis)."""
