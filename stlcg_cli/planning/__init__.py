"""Robust planning: the counterexample-guided loop, its baselines and the falsifier."""
