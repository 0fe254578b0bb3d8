"""The STL language: syntax, analysis and (lazily imported) JAX semantics."""
