#!/usr/bin/env bash
# One command: Blender Surface Deform on a source rig, a target and its ground truth, then the
# error + timing table (Markdown on stdout, JSON beside the outputs). See bench/peer/README.md.
#
# Usage:
#   bench/peer/run_peer.sh [--install] --out DIR
#       ( --ict-person WEIGHTS [--ict DIR]
#       | --source-neutral S.obj --source-shapes DIR|LIST --target T.obj --truth TRUTH_DIR )
#       [--shapes a,b,c] [--falloff F] [--source-vertices RANGES]
#       [--source-landmarks J --target-landmarks J] [--align similarity|similarity-unscaled|rigid] [--no-align]
#       [--vertex-set NAME=FILE ...] [--method NAME=DIR ...] [--repeat N] [--threads N]
#       [--label TEXT] [--per-shape]
#
#   --install            install Blender + numpy first (bench/peer/install_blender.sh; large)
#   --ict-person W       ICT FaceKit onto a same-topology person made by make_target.py with
#                        identity weights W (e.g. 2,-2,2,-2,-2; "0" = the ICT neutral itself);
#                        sets source, target, truth, landmarks (vertex_indices.json, similarity
#                        placement unless --no-align) and the lips/face vertex sets
#   --ict DIR            ICT FaceKit folder (default ../shared/data/ict-facekit)
#   --method NAME=DIR    another method's output in the raw format (e.g. facexfer), same table
#   --threads N          Blender threads (blender -t N; default: Blender's choice)
#   other options go to surface_deform.py / compare.py as documented there.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
PY=${PYTHON:-/usr/bin/python3}  # Debian's python3 (python3-numpy); a pyenv python may lack numpy

install=0 out="" ict="$root/../shared/data/ict-facekit" person="" src="" shapes_src="" tgt=""
truth="" label="" per_shape=() no_align=0 align="similarity" threads=()
sd_opts=() cmp_opts=() src_lm="" tgt_lm=""
die() { echo "run_peer.sh: $*" >&2; exit 2; }
need() { [[ $# -ge 2 && -n "$2" ]] || die "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --install) install=1; shift ;;
    --out) need "$@"; out=$2; shift 2 ;;
    --ict) need "$@"; ict=$2; shift 2 ;;
    --ict-person) need "$@"; person=$2; shift 2 ;;
    --source-neutral) need "$@"; src=$2; shift 2 ;;
    --source-shapes) need "$@"; shapes_src=$2; shift 2 ;;
    --target) need "$@"; tgt=$2; shift 2 ;;
    --truth) need "$@"; truth=$2; shift 2 ;;
    --shapes) need "$@"; sd_opts+=(--shapes "$2"); cmp_opts+=(--shapes "$2"); shift 2 ;;
    --falloff|--source-vertices|--repeat|--strength|--mode)
      need "$@"; sd_opts+=("$1" "$2"); shift 2 ;;
    --source-landmarks) need "$@"; src_lm=$2; shift 2 ;;
    --target-landmarks) need "$@"; tgt_lm=$2; shift 2 ;;
    --align) need "$@"; align=$2; shift 2 ;;
    --no-align) no_align=1; shift ;;
    --vertex-set|--method) need "$@"; cmp_opts+=("$1" "$2"); shift 2 ;;
    --threads) need "$@"; threads=(-t "$2"); shift 2 ;;
    --label) need "$@"; label=$2; shift 2 ;;
    --per-shape) per_shape=(--per-shape); shift ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ -n "$out" ]] || die "--out DIR is required"

if ((install)); then "$here/install_blender.sh"; else "$here/install_blender.sh" --check-only >/dev/null \
  || die "Blender or numpy missing: rerun with --install"; fi

mkdir -p "$out"
if [[ -n "$person" ]]; then
  [[ -z "$src$shapes_src$tgt$truth" ]] || die "--ict-person sets source, target and truth itself"
  [[ -f "$ict/generic_neutral_mesh.obj" ]] || die "no ICT FaceKit in '$ict' (give --ict DIR)"
  src="$ict/generic_neutral_mesh.obj"; shapes_src="$ict"; truth="$out/truth"
  if [[ "$person" =~ ^[0,.\ ]+$ ]]; then
    tgt="$src"
    "$PY" "$here/make_target.py" --ict "$ict" --weights="$person" --truth "$truth" >&2
  else
    tgt="$out/target.obj"
    "$PY" "$here/make_target.py" --ict "$ict" --weights="$person" --out-obj "$tgt" \
      --truth "$truth" >&2
  fi
  src_lm=${src_lm:-$ict/vertex_indices.json}; tgt_lm=${tgt_lm:-$ict/vertex_indices.json}
  cmp_opts+=(--vertex-set "face=$truth/face.json" --vertex-set "lips=$truth/lips.json")
fi
[[ -n "$src" && -n "$shapes_src" && -n "$tgt" && -n "$truth" ]] \
  || die "give --ict-person, or all of --source-neutral --source-shapes --target --truth"
if ((!no_align)) && [[ -n "$src_lm" && -n "$tgt_lm" ]]; then
  sd_opts+=(--source-landmarks "$src_lm" --target-landmarks "$tgt_lm" --align "$align")
fi

sd_out="$out/surface-deform"
log="$out/surface_deform.log"
echo "run_peer.sh: Blender Surface Deform -> $sd_out (log $log)" >&2
set +e
blender -b --factory-startup "${threads[@]}" --python "$here/surface_deform.py" -- \
  --source-neutral "$src" --source-shapes "$shapes_src" --target "$tgt" --out "$sd_out" \
  "${sd_opts[@]}" >"$log" 2>&1
rc=$?
set -e
grep '^\[surface_deform\]\|surface_deform.py: error' "$log" >&2 || true
if [[ $rc -ne 0 ]]; then echo "run_peer.sh: surface_deform.py failed (rc $rc), see $log" >&2; exit 1; fi

"$PY" "$here/compare.py" --truth "$truth" --method "surface-deform=$sd_out" --no-transfer \
  "${cmp_opts[@]}" ${label:+--label "$label"} "${per_shape[@]}" --json "$out/compare.json"
