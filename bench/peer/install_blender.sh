#!/usr/bin/env bash
# Installs Debian's `blender` package (3.4.1 in bookworm) and python3-numpy, then checks that
# Blender runs headless and that its bundled Python can import bpy and numpy.
#
# Idempotent: packages already installed are not fetched again. The Blender package pulls in
# several hundred MB, so nothing calls this unless asked (run_peer.sh --install, or by hand).
#
# Usage: bench/peer/install_blender.sh [--check-only]
#   --check-only  do not install anything; only report whether blender and numpy work.
set -euo pipefail

check_only=0
for a in "$@"; do
  case "$a" in
    --check-only) check_only=1 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "install_blender.sh: unknown option '$a'" >&2; exit 2 ;;
  esac
done

need=()
dpkg-query -W -f='${Status}' blender 2>/dev/null | grep -q 'install ok installed' || need+=(blender)
dpkg-query -W -f='${Status}' python3-numpy 2>/dev/null | grep -q 'install ok installed' || need+=(python3-numpy)

if ((${#need[@]})); then
  if ((check_only)); then
    echo "install_blender.sh: missing packages: ${need[*]} (run without --check-only to install)" >&2
    exit 1
  fi
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  echo "install_blender.sh: installing ${need[*]} (large download) ..." >&2
  # apt-get may be locked by someone else's install on a shared machine: wait for the lock.
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get -o DPkg::Lock::Timeout=600 install -y --no-install-recommends "${need[@]}" >&2
fi

# Headless check: background mode, factory settings, a Python expression that touches bpy and
# numpy (Blender's Python is the system python3 on Debian, so python3-numpy serves both).
out=$(blender -b --factory-startup --python-expr \
  'import bpy, sys, numpy; print("FXPEER_OK", bpy.app.version_string, "numpy", numpy.__version__, "python", sys.version.split()[0])' 2>&1) || {
  echo "$out" >&2; echo "install_blender.sh: blender failed to run headless" >&2; exit 1; }
line=$(grep '^FXPEER_OK' <<<"$out" || true)
if [[ -z "$line" ]]; then
  echo "$out" >&2; echo "install_blender.sh: blender ran but the Python check did not print" >&2; exit 1
fi
blender --version 2>/dev/null | head -1
echo "${line#FXPEER_OK }"
