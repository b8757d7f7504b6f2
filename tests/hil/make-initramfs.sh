#!/usr/bin/env bash
# HIL step (b): the VM's initramfs.
#
#   make-initramfs.sh KERNEL_DIR KVER BUILD_DIR SOURCE_DIR OUT_INITRD
#
# busybox-static, /init (guest-init.sh), a config file naming the build and source folders, and
# the kernel modules the guest needs, listed in /modules/order in dependency order. The order is
# computed from the modules' own `modinfo -F depends`, starting from the top-level modules below
# (for this kernel it comes out as the list in shared/design/hil.md); OMNINAV_HIL_EXTRA_MODULES
# adds more top-level modules (space separated, e.g. "can-gw can-bcm").
set -euo pipefail

die() { echo "hil/make-initramfs: ERROR: $*" >&2; exit 1; }
kdir=${1:?KERNEL_DIR} kname=${2:?KVER} build=${3:?BUILD_DIR} src=${4:?SOURCE_DIR} out=${5:?OUT}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
moddir=$kdir/image/lib/modules/$kname
busybox=$(command -v busybox || true)
[ -n "$busybox" ] || die "busybox is not installed (busybox-static; etc/dev/install-deps.sh)"
file -L "$busybox" | grep -q 'statically linked' || die "$busybox is not static: install busybox-static"
for tool in cpio gzip modinfo; do command -v "$tool" >/dev/null || die "'$tool' is not installed"; done

# virtio transport + 9p for the host exports; vcan and can-raw for SocketCAN; vivid for a real
# V4L2 capture driver. v4l2loopback is loaded after these from the freshly built module.
top_modules="virtio_pci 9pnet_virtio 9p vcan can-raw vivid ${OMNINAV_HIL_EXTRA_MODULES:-}"

declare -A path_of=() done_=()
while IFS= read -r f; do
  b=${f##*/}
  b=${b%.ko}
  path_of[$b]=$f
  path_of[${b//-/_}]=$f
done < <(find "$moddir/kernel" -name '*.ko')
order=()
visit() {  # depth-first: dependencies before the module
  local m=$1 key=${1//-/_}
  [ -n "${done_[$key]:-}" ] && return 0
  local f=${path_of[$m]:-${path_of[$key]:-}}
  [ -n "$f" ] || die "module '$m' not found under $moddir"
  done_[$key]=1
  local d
  for d in $(modinfo -F depends "$f" | tr ',' ' '); do visit "$d"; done
  order+=("$m")
}
for m in $top_modules; do visit "$m"; done
for d in $(modinfo -F depends "$kdir/v4l2loopback/v4l2loopback.ko" | tr ',' ' '); do visit "$d"; done

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root"/{bin,dev,proc,sys,host,modules,etc,tmp}
cp "$busybox" "$root/bin/busybox"
for m in "${order[@]}"; do
  f=${path_of[$m]:-${path_of[${m//-/_}]}}
  cp "$f" "$root/modules/$m.ko"
done
printf '%s\n' "${order[@]}" >"$root/modules/order"
cp "$kdir/v4l2loopback/v4l2loopback.ko" "$root/modules/v4l2loopback.ko"
cp "$here/guest-init.sh" "$root/init"
chmod +x "$root/init"
cat >"$root/etc/omninav-hil.conf" <<CONF
OMNINAV_HIL_BUILD_DIR='$build'
OMNINAV_HIL_SOURCE_DIR='$src'
OMNINAV_HIL_KVER='$kname'
OMNINAV_HIL_KERNEL_DIR='$kdir'
OMNINAV_HIL_CTEST_ARGS='${OMNINAV_HIL_CTEST_ARGS:-}'
CONF
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) >"$out"
echo "hil/make-initramfs: ${#order[@]} modules: ${order[*]} + v4l2loopback" >&2
