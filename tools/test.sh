#!/usr/bin/env bash
# THE test command of this repository (README.md, .ci/run):
#   1. build and package every FMU into dist/          (nhwmm package)
#   2. the Rust tests of the whole workspace            (cargo test --workspace --release)
#   3. lints and formatting                             (cargo clippy --release -D warnings, cargo fmt --check)
#   4. the Python package nhwmm, rebuilt if its sources changed (tools/python-package.sh),
#      then the Python tests, which load dist/*.fmu with fmpy and fmu-manipulation-toolbox
#      as outside users do, and run them through nhwmm   (pytest tests/python)
# Stops at the first failing step. Python: $NHWMM_PYTHON, default .venv/bin/python
# (tools/setup.sh creates it).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
python="${NHWMM_PYTHON:-.venv/bin/python}"

step() { printf '\n=== %s\n' "$*"; }

if [[ ! -x "$python" ]] && ! command -v "$python" >/dev/null; then
    echo "test.sh: no Python at $python: run tools/setup.sh first (or set NHWMM_PYTHON)" >&2
    exit 1
fi

step "package the FMUs: cargo run --release -p nhwmm-tools -- package"
cargo run --release -p nhwmm-tools -- package

step "Rust tests: cargo test --workspace --release"
cargo test --workspace --release

# --release: the lints reuse the build scripts and proc-macros of the release build
# above instead of compiling them again for the dev profile
step "lints: cargo clippy --release --workspace --all-targets -- -D warnings"
cargo clippy --release --workspace --all-targets -- -D warnings

step "formatting: cargo fmt --all --check"
cargo fmt --all --check

step "the Python package nhwmm (python/): tools/python-package.sh"
NHWMM_PYTHON="$python" tools/python-package.sh

step "Python tests: $python -m pytest tests/python"
set +e
"$python" -m pytest -p no:cacheprovider -v tests/python
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
    echo "test.sh: pytest collected no tests in tests/python: that is a failure" >&2
    exit 1
fi
exit "$rc"
