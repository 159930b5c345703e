#!/usr/bin/env bash
# Builds the Python package `nhwmm` (python/: PyO3, maturin) as a release wheel into
# target/wheels/ and installs it into .venv (or $NHWMM_PYTHON's environment), when its
# sources changed since the last install: python/, the Rust crates it runs
# (studies, cosim, fmi-layer, modelDescription, robot, workspace-hack), Cargo.toml, Cargo.lock.
# Run by tools/setup.sh and tools/test.sh; --force rebuilds and reinstalls anyway.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
python="${NHWMM_PYTHON:-.venv/bin/python}"
bin="$(dirname "$python")"
maturin="$bin/maturin"
if [[ ! -x "$maturin" ]]; then
    echo "python-package: no maturin in $bin: run tools/setup.sh (tools/requirements.txt pins it)" >&2
    exit 1
fi
target="${CARGO_TARGET_DIR:-target}"
stamp="$target/wheels/.installed"
sources=(python studies cosim fmi-layer modelDescription robot workspace-hack Cargo.toml Cargo.lock)
if [[ "${1:-}" != "--force" && -f "$stamp" ]] && "$python" -c 'import nhwmm' 2>/dev/null \
    && [[ -z "$(find "${sources[@]}" -newer "$stamp" -type f ! -name '*.pyc' -print -quit)" ]]; then
    echo "python-package: nhwmm up to date in $("$python" -c 'import sys; print(sys.prefix)')"
    exit 0
fi
rm -f "$target"/wheels/nhwmm-*.whl
"$maturin" build --release --strip --quiet -m python/Cargo.toml -i "$python" -o "$target/wheels"
"$python" -m pip install --disable-pip-version-check --quiet --force-reinstall --no-deps "$target"/wheels/nhwmm-*.whl
touch "$stamp"
"$python" -c 'import nhwmm; print("python-package: installed nhwmm from", nhwmm.__file__)'
