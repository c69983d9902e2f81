"""Design studies: many variants of a vehicle on both engines (sweeps)."""
