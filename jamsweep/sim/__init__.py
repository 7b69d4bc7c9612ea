"""The simulation: one run from its resolved spec to a static packing and its observables.

kernel/ holds the Numba kernels (pure functions over arrays); spec, settings and units the
resolved parameters and the formulas derived from them; state, scene and run the driver of one
run; shared the growth path that many runs branch off; checkpoint its restart files;
observables the measures of a static packing. Nothing here knows about campaigns or files of
results: jamsweep.campaign builds on this, never the other way round.
"""
