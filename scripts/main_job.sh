#!/usr/bin/env bash
# The main job on the bundled default: the sample webcam clip becomes a 3D face, and every ICT
# FaceKit expression is transferred onto it (facexfer demo). Outputs in out/demo/.
set -euo pipefail
build=${1:-build}
data=${2:-.cache/data}
"$build/facexfer" info "$data/ict-facekit"
FACEXFER_DATA="$data" "$build/facexfer" demo -o out/demo
echo "[main] wrote out/demo/ (face_expressions.glb, contact_sheet.png, reports)" >&2
