#!/usr/bin/env bash
# The main job: package the FMUs into dist/ and run the plant through its .fmu
# (rust-fmi, 1 ms steps), writing results/plant/plant.{csv,png} (the public reference
# case, compared with shared/reference when it is there) and results/plant-smooth/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo run --release -p nhwmm-tools -- package
cargo run --release -p nhwmm-tools -- simulate-plant --profile reference --stop 3 --out results/plant
cargo run --release -p nhwmm-tools -- simulate-plant --profile smooth --stop 6 --out results/plant-smooth
