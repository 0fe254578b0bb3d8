# pre-commit hooks offered by this repository (https://pre-commit.com).
# In a project that keeps mission files under specs/:
#   repos:
#     - repo: <this repository's URL>
#       rev: <a tag or commit>
#       hooks:
#         - id: stlplan-check
- id: stlplan-check
  name: stlplan check (mission files)
  description: Load and validate STL mission files; located errors, non-zero exit if any fails.
  entry: stlplan check
  language: python
  files: ^specs/.*\.ya?ml$
  types: [yaml]
  pass_filenames: true
