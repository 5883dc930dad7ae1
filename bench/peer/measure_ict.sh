#!/usr/bin/env bash
# The first measurement of the peer (bench/peer/README.md, "First measurements"): Blender Surface
# Deform with ICT FaceKit as the source, onto ICT FaceKit itself (10 and all 57 expressions) and
# onto two same-topology persons (identity modes 000-004 at +-2 and +-3), in four set-ups each;
# then one combined table per person. Every run binds and plays all shapes 3 times (--repeat 3).
# About 10 minutes on a busy 2-core machine.
#
# Usage: bench/peer/measure_ict.sh OUT_DIR [--ict DIR]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
[[ $# -ge 1 ]] || { sed -n '2,9p' "$0"; exit 2; }
F=$1; shift
ict_opt=("$@")
PY=${PYTHON:-/usr/bin/python3}
R="$here/run_peer.sh"
mkdir -p "$F"
TEN=jawOpen,mouthSmile_L,eyeBlink_L,browInnerUp_L,mouthPucker,mouthFunnel,cheekPuff_L,noseSneer_L,mouthClose,jawLeft
run() { local name=$1; shift; echo "measure_ict.sh: $name" >&2
  "$R" --out "$F/$name" "${ict_opt[@]}" --repeat 3 "$@" >"$F/$name.md" 2>"$F/$name.err" \
    || { cat "$F/$name.err" >&2; exit 1; }; }
run self10 --ict-person 0 --shapes "$TEN"
run self --ict-person 0
for P in "2,-2,2,-2,-2:A" "3,-3,3,-3,-3:B"; do
  W=${P%%:*}; N=${P##*:}
  run "${N}_whole" --ict-person "$W"
  run "${N}_skin" --ict-person "$W" --source-vertices 0-14061
  run "${N}_skin_unscaled" --ict-person "$W" --source-vertices 0-14061 --align similarity-unscaled
  run "${N}_noalign" --ict-person "$W" --no-align
  "$PY" "$here/compare.py" --truth "$F/${N}_whole/truth" \
    --label "ICT FaceKit -> same topology person $N (identity weights $W)" \
    --method "SD similarity, whole source=$F/${N}_whole/surface-deform" \
    --method "SD similarity, source 0-14061=$F/${N}_skin/surface-deform" \
    --method "SD similarity-unscaled, source 0-14061=$F/${N}_skin_unscaled/surface-deform" \
    --method "SD not aligned, whole source=$F/${N}_noalign/surface-deform" --no-transfer \
    --vertex-set "face=$F/${N}_whole/truth/face.json" \
    --vertex-set "lips=$F/${N}_whole/truth/lips.json" --json "$F/table_$N.json" >"$F/table_$N.md"
done
cat "$F/self10.md" "$F/self.md" "$F/table_A.md" "$F/table_B.md"
