"""Path post-processing: polylines, Dubins curves (2D and 3D) and smoothing."""
