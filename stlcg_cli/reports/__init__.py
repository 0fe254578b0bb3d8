"""Reports for CI systems: JUnit XML and GitHub Actions workflow commands, from generic cases."""
