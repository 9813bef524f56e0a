"""Experiments: the external voxel benchmark, the paper's comparison, sweeps."""
