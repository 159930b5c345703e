#!/usr/bin/env bash
# The benchmarks (not tests; numbers in docs/benchmarks.md):
#   1. criterion: ns per 1 ms doStep of NhwmmPlant and of NhwmmController through the
#      C ABI (rust-fmi) and through the Model trait
#                                   (cargo bench --bench plant_step --bench controller_step)
#   2. fmpy: us per step of a Python master loop, plant beside the NhwmmFloor FMU
#                                                  (tools/bench_fmpy.py)
#   3. callgrind: instructions per step, plant and floor (valgrind --tool=callgrind)
#   4. cosim: case 1 (20 s, controller + plant) in the Rust Gauss-Seidel master
#      (tools/bench_case1.py: nhwmm run --no-output, 15 runs) and in its fmpy twin
#      (tools/bench_cosim_fmpy.py)
#   5. contact: NhwmmContactPlant's 1 ms step against mj_step on its own MuJoCo model,
#      and the speed/accuracy table (cargo bench --bench contact_cost [-- table])
# Usage: tools/bench.sh [criterion|fmpy|callgrind|cosim|contact]... (default: the
# first four)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
python="${NHWMM_PYTHON:-.venv/bin/python}"
parts=("$@")
((${#parts[@]})) || parts=(criterion fmpy callgrind cosim)

cargo run --release -p nhwmm-tools -- package
cargo run --release -p nhwmm-tools -- package --fmu NhwmmFloor --out target/bench-fmus
plant=dist/NhwmmPlant.fmu
floor=target/bench-fmus/NhwmmFloor.fmu

for part in "${parts[@]}"; do
    case "$part" in
    contact)
        echo "=== contact"
        cargo bench -p nhwmm-tools --bench contact_cost
        cargo bench -p nhwmm-tools --bench contact_cost -- table
        ;;
    criterion)
        echo "=== criterion"
        cargo bench -p nhwmm-tools --bench plant_step --bench controller_step
        ;;
    cosim)
        echo "=== cosim: case 1 in the Rust master (stepping time per variant, 15 runs)"
        "$python" tools/bench_case1.py --runs 15
        echo "=== cosim: case 1 in the fmpy master"
        "$python" tools/bench_cosim_fmpy.py dist/NhwmmController.fmu "$plant"
        ;;
    fmpy)
        echo "=== fmpy"
        "$python" tools/bench_fmpy.py "$plant" "$floor"
        ;;
    callgrind)
        echo "=== callgrind"
        command -v valgrind >/dev/null || { echo "valgrind missing: tools/setup.sh --bench" >&2; exit 1; }
        cargo build --release -p nhwmm-tools --bin plant-steps
        n=2000
        out=$(mktemp -d)
        for fmu in "$plant" "$floor"; do
            ir() {
                valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1" \
                    target/release/plant-steps "$1" "$fmu" >/dev/null 2>&1
                awk '/^(summary|totals):/ {print $2; exit}' "$out/cg.$1"
            }
            base=$(ir 0)
            total=$(ir "$n")
            echo "$(basename "$fmu"): Ir(0) = $base, Ir($n) = $total, Ir per step = $(( (total - base) / n ))"
        done
        rm -rf "$out"
        ;;
    *)
        echo "unknown part $part (criterion, fmpy, callgrind, cosim, contact)" >&2
        exit 2
        ;;
    esac
done
