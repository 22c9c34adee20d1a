#!/usr/bin/env bash
# The documentation site: installs the docs extra of pyproject.toml (Sphinx)
# into the virtual environment, then builds docs/ to build/docs/html with
# warnings as errors.
#   bash scripts/docs.sh
# Needs the package installed in the venv (bash scripts/quickstart.sh run or
# test): autodoc imports it. Environment: VENV (default .venv), OUT (default
# build/docs/html).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
VENV="${VENV:-.venv}"
OUT="${OUT:-build/docs/html}"
py="$VENV/bin/python"

say() { printf '\n== %s\n' "$*"; }

if ! [ -x "$py" ] || ! "$py" -c "import granular" >/dev/null 2>&1; then
  echo "docs.sh: granular is not installed in $VENV; run bash scripts/quickstart.sh run (or test) first" >&2
  exit 1
fi

# The extra's requirements alone: `pip install ".[docs]"` would rebuild the
# package itself.
say "installing the docs extra"
mapfile -t requirements < <("$py" - <<'PY'
try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11: tomli, a dependency of granular there
    import tomli as tomllib
with open("pyproject.toml", "rb") as f:
    print("\n".join(tomllib.load(f)["project"]["optional-dependencies"]["docs"]))
PY
)
"$py" -m pip install -q "${requirements[@]}"

say "building the documentation (Sphinx, warnings as errors) -> $OUT"
GRANULAR_PETSC_ARGV=0 "$py" -m sphinx -W --keep-going -b html docs "$OUT"
say "documentation in $OUT/index.html"
