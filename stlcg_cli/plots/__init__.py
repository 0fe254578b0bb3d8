"""Figures of plans and benchmark results (matplotlib, headless; the optional [plot] extra)."""
