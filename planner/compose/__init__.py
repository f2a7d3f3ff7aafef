"""Sequential composition (Ch. 4 of the seed): placed primitives joined by transitions,
assembled into one minimum-jerk problem. Pure numerics: no file I/O."""
