"""Motion capture: recordings read from C3D, BVH, TRC and marker CSV (readers in
`planner.io`), gap filling, zero-phase filtering, reference-marker subtraction and
segmentation into primitives (§4.1 of the seed)."""
