# Lint and format before every commit: `pip install pre-commit && pre-commit install`.
# Local hooks run the ruff of the project's own environment (the version the `test` extra
# pins), so the hook and .ci/run can never disagree and nothing is downloaded.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types_or: [python, pyi]
      - id: no-large-files
        name: no file over 16 MiB
        entry: bash -c 'for f in "$@"; do s=$(stat -c %s "$f"); if [ "$s" -gt 16777216 ]; then echo "$f is $s bytes"; exit 1; fi; done' --
        language: system
