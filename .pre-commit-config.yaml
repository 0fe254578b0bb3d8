# Hooks for contributors (https://pre-commit.com): the same checks as CI, at the same versions.
#   pip install pre-commit && pre-commit install      # once, inside the dev venv
#   pre-commit run --all-files                        # what CI's lint and type steps would say
# The versions are the [dev] pins in pyproject.toml; tests/test_toolchain.py keeps them equal.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check (pinned)
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.8"]
        types_or: [python, pyi]
      # mypy reads the project's own dependencies (jax, numpy, lark, typer), so it runs in
      # the dev venv (pip install -e ".[dev]"), which holds the pinned mypy and its stubs.
      - id: mypy
        name: mypy --strict (the dev venv's pinned mypy)
        entry: python -m mypy
        language: system
        types_or: [python, pyi]
        pass_filenames: false
      - id: stlplan-check
        name: stlplan check (mission files)
        entry: stlplan check
        language: system
        files: ^specs/.*\.ya?ml$
        types: [yaml]
        pass_filenames: true
