#!/usr/bin/env bash
# The main job on the bundled default: describe the ICT FaceKit rig and convert it to one GLB
# with its 57 expressions as named morph targets and the 68 landmarks, in out/.
set -euo pipefail
build=${1:-build}
data=${2:-.cache/data}
mkdir -p out
"$build/facexfer" info "$data/ict-facekit"
"$build/facexfer" convert "$data/ict-facekit" -o out/ict-facekit.glb
echo "[main] wrote out/ict-facekit.glb" >&2
