"""Mission files: the validated problem description and its simulation."""
