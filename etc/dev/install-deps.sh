#!/usr/bin/env bash
# Installs, with apt-get only, every Debian 12 package omninav needs to build, test and run its
# simulator and hardware-in-the-loop VM. Safe to run again: it installs only what is missing.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

mapfile -t wanted < <(grep -v -E '^\s*(#|$)' "$here/debian-packages.txt")
# The HIL VM boots Debian's own kernel: we need the headers of exactly the version that
# linux-image-amd64 depends on (the image itself is only unpacked, never installed).
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ! -f /var/lib/apt/lists/lock ] || [ -z "$(ls /var/lib/apt/lists/ 2>/dev/null | grep -v -E '^(lock|partial|auxfiles)$')" ] \
   || [ "${#missing[@]}" -gt 0 ]; then
  $SUDO apt-get update -q
fi
kver=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/.*Depends: linux-image-\(.*\)-amd64$/\1/p' | head -n1)
if [ -n "$kver" ]; then
  dpkg-query -W -f='${Status}' "linux-headers-$kver-amd64" 2>/dev/null | grep -q "install ok installed" \
    || missing+=("linux-headers-$kver-amd64")
fi
if [ "${#missing[@]}" -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
