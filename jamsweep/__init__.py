"""jamsweep: size-ratio x area-fraction campaigns of DEM jamming runs of 2D bidisperse disks."""

__version__ = "0.1.0"
