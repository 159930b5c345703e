#!/usr/bin/env bash
# The main job:
#   1. package the FMUs and the SSPs into dist/                  (nhwmm package)
#   2. the plant alone through its .fmu: results/plant/ (the public reference case,
#      compared with data/reference/), results/plant-smooth/
#   3. case 1 of the paper end to end through the Gauss-Seidel master, controller +
#      plant FMUs, kinematic and dynamic null-space controllers: results/case1/
#      (kinematic.csv, dynamic.csv, metrics.json, case1.png, kinematic.gif,
#      dynamic.gif)                                             (nhwmm run --case 1)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo run --release -p nhwmm-tools -- package
cargo run --release -p nhwmm-tools -- simulate-plant --profile reference --stop 3 --out results/plant
cargo run --release -p nhwmm-tools -- simulate-plant --profile smooth --stop 6 --out results/plant-smooth
cargo run --release -p nhwmm-tools -- run --case 1 --out results/case1
