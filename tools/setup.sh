#!/usr/bin/env bash
# Prepares a machine (Debian 12) for the build, the main job and the tests; safe to
# run again (it only installs what is missing).
#   - Debian packages: a C toolchain and libclang (fmi-sys runs bindgen and cc),
#     binutils (objcopy strips the FMU binaries), python3 with venv, libtbb12 (the
#     Ecos engine of ecospy links it: tests/python/test_engines.py); with --bench
#     also valgrind (docs/benchmarks.md)
#   - .venv: a Python virtual environment with the pinned packages of
#     tools/requirements.txt (fmpy, fmu-manipulation-toolbox, numpy, pytest, the
#     co-simulation engines ecospy and libcosimpy, and
#     cargo-zigbuild + ziglang, which build the FMU binaries for glibc 2.17; maturin;
#     mujoco, whose libmujoco.so.3.17.0 NhwmmContactPlant links and ships)
#   - .venv/mujoco: libmujoco.so and libmujoco.so.3.17.0, links into the mujoco
#     wheel; .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR (mujoco-rs) at it
#   - the Python package nhwmm (python/), built by maturin and installed into .venv
#     (tools/python-package.sh)
# Rust itself (cargo and rustc >= 1.95, which the contact crates need; clippy, rustfmt) must
# already be installed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

packages=(build-essential binutils pkg-config libclang-dev python3 python3-venv python3-pip libtbb12)
if [[ "${1:-}" == "--bench" ]]; then
    packages+=(valgrind)
fi

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if ((${#missing[@]})); then
    echo "setup: installing Debian packages: ${missing[*]}"
    sudo=()
    if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
    "${sudo[@]}" apt-get update
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
    echo "setup: Debian packages present"
fi

for tool in cargo rustc; do
    if ! command -v "$tool" >/dev/null; then
        echo "setup: $tool not found: install Rust (https://rustup.rs), then run this again" >&2
        exit 1
    fi
done
for component in clippy fmt; do
    if ! cargo "$component" --version >/dev/null 2>&1; then
        echo "setup: cargo $component not found: rustup component add ${component/fmt/rustfmt}" >&2
        exit 1
    fi
done

venv=.venv
stamp="$venv/.nhwmm-requirements"
if [[ ! -x "$venv/bin/python" ]]; then
    echo "setup: creating $venv"
    python3 -m venv "$venv"
fi
if [[ ! -f "$stamp" ]] || ! cmp -s tools/requirements.txt "$stamp"; then
    echo "setup: installing Python packages into $venv"
    "$venv/bin/python" -m pip install --disable-pip-version-check --quiet --upgrade pip
    "$venv/bin/python" -m pip install --disable-pip-version-check --quiet -r tools/requirements.txt
    cp tools/requirements.txt "$stamp"
else
    echo "setup: Python packages in $venv up to date"
fi
"$venv/bin/python" -c 'import fmpy, fmu_manipulation_toolbox, numpy, pytest, ecospy, libcosimpy; print("setup: fmpy", fmpy.__version__, "| numpy", numpy.__version__, "| pytest", pytest.__version__, "| ecospy and libcosimpy import")'
# mujoco-rs links `-lmujoco` from MUJOCO_DYNAMIC_LINK_DIR (.cargo/config.toml): the
# wheel ships only the versioned name, so give it both, under a path that does not
# name the Python version
wheel_lib=$("$venv/bin/python" -c 'import importlib.util, os; print(os.path.dirname(importlib.util.find_spec("mujoco").origin))')
mkdir -p "$venv/mujoco"
ln -sfn "$(realpath --relative-to="$venv/mujoco" "$wheel_lib")/libmujoco.so.3.17.0" "$venv/mujoco/libmujoco.so.3.17.0"
ln -sfn libmujoco.so.3.17.0 "$venv/mujoco/libmujoco.so"
test -f "$venv/mujoco/libmujoco.so" || { echo "setup: $venv/mujoco/libmujoco.so does not resolve" >&2; exit 1; }
echo "setup: $("$venv/bin/cargo-zigbuild" --version) | zig $("$venv/bin/python" -m ziglang version)"
echo "setup: $("$venv/bin/maturin" --version)"
NHWMM_PYTHON="$venv/bin/python" tools/python-package.sh
