#!/usr/bin/env bash
# Downloads the sample face rigs from their public sources into DEST (default .cache/data),
# laid out like ../shared/data. Used by setup.sh only when ../shared/data is absent.
# Each folder keeps the LICENSE of the project it came from.
set -euo pipefail
dest=${1:-.cache/data}
mkdir -p "$dest"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
get() { curl -fsSL --retry 3 -o "$2" "$1"; }
echo "[fetch_data] ICT FaceKit (MIT): github.com/ICT-VGL/ICT-FaceKit, FaceXModel" >&2
get https://github.com/ICT-VGL/ICT-FaceKit/archive/refs/heads/master.tar.gz "$tmp/ict.tgz"
tar -xzf "$tmp/ict.tgz" -C "$tmp"
mkdir -p "$dest/ict-facekit.tmp"
cp "$tmp"/ICT-FaceKit-*/FaceXModel/*.obj "$tmp"/ICT-FaceKit-*/FaceXModel/vertex_indices.json "$dest/ict-facekit.tmp/"
cp "$tmp"/ICT-FaceKit-*/LICENSE "$dest/ict-facekit.tmp/"
rm -rf "$dest/ict-facekit" && mv "$dest/ict-facekit.tmp" "$dest/ict-facekit"

echo "[fetch_data] Jeeliz boy and fox (Apache-2.0): github.com/jeeliz/jeelizWeboji, meshConverter/meshes" >&2
get https://github.com/jeeliz/jeelizWeboji/archive/refs/heads/master.tar.gz "$tmp/jeeliz.tgz"
tar -xzf "$tmp/jeeliz.tgz" -C "$tmp"
for m in boy fox; do
  rm -rf "$dest/jeeliz-$m" && mkdir -p "$dest/jeeliz-$m"
  cp "$tmp"/jeelizWeboji-*/meshConverter/meshes/$m/*.obj "$dest/jeeliz-$m/"
  cp "$tmp"/jeelizWeboji-*/meshConverter/meshes/$m/*.jpg "$dest/jeeliz-$m/" 2>/dev/null || true
  cp "$tmp"/jeelizWeboji-*/LICENSE "$dest/jeeliz-$m/"
done

echo "[fetch_data] MediaPipe canonical face (Apache-2.0): github.com/google-ai-edge/mediapipe" >&2
mkdir -p "$dest/mediapipe"
get https://raw.githubusercontent.com/google-ai-edge/mediapipe/master/mediapipe/modules/face_geometry/data/canonical_face_model.obj \
  "$dest/mediapipe/canonical_face_model.obj"
get https://raw.githubusercontent.com/google-ai-edge/mediapipe/master/LICENSE "$dest/mediapipe/LICENSE"
# Lee Perry-Smith (CC BY 3.0) ships in three.js's examples as JSON v2, which needs a conversion to
# OBJ; it is only used by the video tests. See README, "Data".
echo "[fetch_data] done: $dest" >&2
