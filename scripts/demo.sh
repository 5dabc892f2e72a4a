#!/usr/bin/env bash
# Quick start, command 1: installs the dependencies, builds, and runs the main job: the inverse
# design of the embedded paper-A problem on the 4 x 8 lattice (`reflector demo`, 90 s: the fast
# method with its conic start, then the tracer,
# under 2 minutes in all on 2 cores). The results land in reflector-demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
echo
build/src/reflector demo --out reflector-demo "$@"
