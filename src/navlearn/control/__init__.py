"""Local planners: the DWA over a fixed 63-candidate (v, w) lattice and the learned selector.
`control` never imports `planning`: a global path is just an (N, 2) array."""
