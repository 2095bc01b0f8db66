# pre-commit hooks: `pip install -e ".[lint]" && pre-commit install` once, then
# they run on every commit (`pre-commit run --all-files` runs them on the tree).
# The revisions are pinned; `pre-commit autoupdate` moves them forward.
repos:
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v6.0.0
    hooks:
      - id: trailing-whitespace
        args: [--markdown-linebreak-ext=md]
        exclude: ^reference_data/  # fixtures stay byte for byte as the simulators wrote them
      - id: end-of-file-fixer
        exclude: ^reference_data/
      - id: check-yaml
      - id: check-toml

  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.16.4
    hooks:
      - id: ruff-check
        args: [--fix]
      - id: ruff-format

  - repo: https://github.com/pre-commit/mirrors-mypy
    rev: v1.19.1
    hooks:
      - id: mypy
        # the configured core ([tool.mypy] files in pyproject.toml), not the staged files one by one
        args: []
        pass_filenames: false
        files: ^granfabric/
        additional_dependencies: ["numpy>=1.24", "hypothesis>=6.80"]
