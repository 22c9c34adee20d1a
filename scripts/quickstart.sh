#!/usr/bin/env bash
# One-command set-up for a fresh Debian/Ubuntu machine, then either the main
# job or the whole test suite:
#   bash scripts/quickstart.sh run    # system packages, venv, package, main job
#   bash scripts/quickstart.sh test   # system packages, venv, package, all tests
# Environment: PYTHON (interpreter for the venv, default python3), VENV
# (default .venv), OUT (main-job output folder, default results).
set -euo pipefail

mode="${1:-run}"
case "$mode" in run|test) ;; *) echo "usage: $0 run|test" >&2; exit 2 ;; esac

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"
OUT="${OUT:-results}"

say() { printf '\n== %s\n' "$*"; }

# -- system packages (Debian names) -------------------------------------------
# libopenblas0-serial: an optimised BLAS for MUMPS's dense fronts in place
# of the reference one (the 2D direct solves at 64 x 320 cells are 2x
# faster; single-threaded, so MPI ranks do not oversubscribe the cores).
packages=(petsc-dev libsundials-dev libeigen3-dev libopenmpi-dev openmpi-bin
          pkg-config cmake ninja-build g++ catch2 python3-dev python3-venv
          libopenblas0-serial clang-format)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing system packages: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  say "system packages present"
fi

# -- MPI as root (containers, CI) ---------------------------------------------
if [ "$(id -u)" -eq 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
export OMPI_MCA_rmaps_base_oversubscribe=1

# -- virtual environment and the package --------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  say "creating virtual environment $VENV"
  "$PYTHON" -m venv "$VENV"
fi
py="$VENV/bin/python"
"$py" -m pip install -q --upgrade pip
# The main job installs the package alone (a missing run-time dependency
# shows there); the tests add their own extra.
if [ "$mode" = run ]; then
  say "building and installing granular (pip install .)"
  "$py" -m pip install .
else
  say "building and installing granular with its test extra (pip install '.[test]')"
  "$py" -m pip install ".[test]"
fi

if [ "$mode" = run ]; then
  say "main job: fully developed flow of glass beads in a vertical chute -> $OUT/"
  "$py" examples/vertical_chute.py --out "$OUT"
  exit 0
fi

# -- tests --------------------------------------------------------------------
say "lint and format (ruff: pyproject.toml; clang-format: .clang-format)"
"$VENV/bin/ruff" check python tests examples benchmarks
"$VENV/bin/ruff" format --check python tests examples benchmarks
git ls-files 'cpp/*.cpp' 'cpp/*.h' 'tests/cpp/*.cpp' 'tests/cpp/*.h' \
    'python/granular/wrappers/*.cpp' 'python/granular/wrappers/*.h' | xargs clang-format --dry-run -Werror

say "C++ unit tests (ctest: serial and mpirun -n 2)"
cmake -S . -B build/cpp-tests -G Ninja -DGRANULAR_BUILD_PYTHON=OFF -DGRANULAR_BUILD_TESTS=ON
cmake --build build/cpp-tests
ctest --test-dir build/cpp-tests --output-on-failure

# Run the Python tests from their folder so that the installed package, not
# the source tree, is imported.
say "Python tests (serial)"
(cd tests/python && "../../$py" -m pytest -q -p no:cacheprovider)

say "Python tests (mpirun -n 2)"
(cd tests/python && mpirun -n 2 "../../$py" -m pytest -q -p no:cacheprovider)

say "all tests passed"
