#!/usr/bin/env bash
# HIL step (a): Debian's own kernel and v4l2loopback for the VM, cached.
#
#   prepare-kernel.sh CACHE_DIR
#
# Fetches, with `apt-get download` from Debian's archive only, linux-image-<ver>-amd64 and
# v4l2loopback-source, where <ver> is what linux-image-amd64 depends on; unpacks both with
# `dpkg -x`; builds v4l2loopback.ko against /usr/src/linux-headers-<ver>-amd64 (installed by
# etc/dev/install-deps.sh); runs depmod on the unpacked tree so that `modprobe` works in the guest.
# Everything lands in CACHE_DIR/<ver>/ and is reused on the next run (a stamp per step).
# Prints the kernel version on its last line of stdout. Fails with a clear message on anything
# missing: the HIL test must never skip silently.
set -euo pipefail

die() { echo "hil/prepare-kernel: ERROR: $*" >&2; exit 1; }
cache=${1:?usage: prepare-kernel.sh CACHE_DIR}
mkdir -p "$cache"
cache=$(cd "$cache" && pwd)

kver=$(apt-cache depends linux-image-amd64 2>/dev/null \
  | sed -n 's/.*Depends: linux-image-\(.*\)-amd64$/\1/p' | head -n1)
[ -n "$kver" ] || die "cannot tell which kernel linux-image-amd64 depends on (run 'apt-get update', or etc/dev/install-deps.sh)"
kname="$kver-amd64"
headers=/usr/src/linux-headers-$kname
[ -f "$headers/Makefile" ] || die "$headers is missing: install linux-headers-$kname (etc/dev/install-deps.sh does)"
for tool in apt-get dpkg make gcc depmod modinfo tar; do
  command -v "$tool" >/dev/null || die "'$tool' is not installed (etc/dev/install-deps.sh)"
done

dir=$cache/$kname
mkdir -p "$dir/debs"

# 1. Download (the archive's own client; the _apt sandbox user cannot write into a build folder).
if [ ! -f "$dir/debs.stamp" ]; then
  echo "hil/prepare-kernel: downloading linux-image-$kname and v4l2loopback-source" >&2
  (cd "$dir/debs" && rm -f ./*.deb &&
   apt-get download -q -o APT::Sandbox::User=root "linux-image-$kname" v4l2loopback-source >&2) \
    || die "apt-get download failed (is Debian's archive reachable?)"
  touch "$dir/debs.stamp"
fi

# 2. Unpack.
if [ ! -f "$dir/unpack.stamp" ]; then
  echo "hil/prepare-kernel: unpacking" >&2
  rm -rf "$dir/image" "$dir/v4l2loopback-source" "$dir/v4l2loopback"
  dpkg -x "$dir"/debs/linux-image-"$kname"_*.deb "$dir/image"
  dpkg -x "$dir"/debs/v4l2loopback-source_*.deb "$dir/v4l2loopback-source"
  mkdir -p "$dir/v4l2loopback"
  tar -xjf "$dir/v4l2loopback-source/usr/src/v4l2loopback.tar.bz2" -C "$dir/v4l2loopback" \
    --strip-components=2 modules/v4l2loopback
  [ -f "$dir/image/boot/vmlinuz-$kname" ] || die "no vmlinuz-$kname in the unpacked image"
  touch "$dir/unpack.stamp"
fi

# 3. Build v4l2loopback against the matching headers (about 5 s on an idle machine).
if [ ! -f "$dir/v4l2loopback.stamp" ]; then
  echo "hil/prepare-kernel: building v4l2loopback.ko against $headers" >&2
  make -s -C "$headers" M="$dir/v4l2loopback" modules >"$dir/v4l2loopback-build.log" 2>&1 \
    || { cat "$dir/v4l2loopback-build.log" >&2; die "building v4l2loopback failed"; }
  vm=$(modinfo -F vermagic "$dir/v4l2loopback/v4l2loopback.ko" | cut -d' ' -f1)
  [ "$vm" = "$kname" ] || die "v4l2loopback.ko was built for '$vm', not '$kname'"
  touch "$dir/v4l2loopback.stamp"
fi

# 4. modules.dep for the unpacked tree, so `modprobe` works inside the guest's chroot.
if [ ! -f "$dir/depmod.stamp" ]; then
  depmod -b "$dir/image" "$kname" || die "depmod failed"
  touch "$dir/depmod.stamp"
fi

echo "$kname"
