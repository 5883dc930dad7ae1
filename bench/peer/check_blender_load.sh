#!/usr/bin/env bash
# Imports each GLB into Blender (headless, its own glTF importer at default options) and checks
# that Blender sees what facexfer wrote: the vertices in order, one named shape key per morph
# target at the right place, and a --frames animation as a shape-key action (blender_load.py
# says what exactly). Exit 0 when every GLB passes, 1 otherwise.
#
# Usage: bench/peer/check_blender_load.sh OUT.glb [MORE.glb ...]
#   Needs Blender (bench/peer/install_blender.sh installs Debian's). With Debian 12's Blender
#   3.4.1 the check applies the numpy shim that any glTF import needs there (blender_load.py).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if (($# == 0)) || [[ $1 == -h || $1 == --help ]]; then sed -n 2,9p "$0"; exit $(( $# == 0 ? 2 : 0 )); fi
"$here/install_blender.sh" --check-only >/dev/null ||
  { echo "check_blender_load.sh: Blender is missing or does not run: bench/peer/install_blender.sh" >&2; exit 1; }
failed=0
for glb in "$@"; do
  if [[ ! -f $glb ]]; then echo "check_blender_load.sh: $glb: no such file" >&2; failed=1; continue; fi
  echo "== $glb"
  # Blender's own chatter (import timings, FutureWarnings) goes; the checks' lines and errors stay.
  rc=0
  out=$(blender -b --factory-startup --python-exit-code 1 --python "$here/blender_load.py" -- "$glb" 2>&1) || rc=$?
  grep -E '^(ok|FAIL) |Error|error:|not a glTF|usage:' <<<"$out" || true
  if ((rc != 0)); then echo "check_blender_load.sh: $glb: FAILED (Blender exit code $rc)" >&2; failed=1; fi
done
exit "$failed"
