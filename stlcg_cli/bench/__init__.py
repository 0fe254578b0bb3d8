"""Benchmarks: many (mission, method, seed) trials, each judged by the same falsifier."""
