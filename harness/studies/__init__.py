"""Studies: sweeps of runs and exact results, computed on an executor; numbers, not pictures."""
