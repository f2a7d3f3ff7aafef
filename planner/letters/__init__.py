"""Letter primitives from a stroke font (Hershey fonts; §7.2 of the seed)."""
