#!/usr/bin/env bash
# The host side of the `hil` CTest test: prepares Debian's kernel and v4l2loopback (cached),
# builds the initramfs, boots qemu-system-x86_64 with the host root read-only over 9p and the
# build folder writable, and returns the guest's `ctest -L hil_guest` exit code.
#
#   run-hil.sh BUILD_DIR SOURCE_DIR
#
# Environment: OMNINAV_HIL_CACHE (default BUILD_DIR/hil/cache) keeps the downloads and the built
# module; OMNINAV_HIL_TIMEOUT_S (default 900) bounds the VM run; OMNINAV_HIL_CTEST_ARGS are added
# to the guest's ctest (e.g. "-R camera"); OMNINAV_HIL_EXTRA_MODULES adds kernel modules.
# Anything missing is an error, never a skip: in CI the HIL tests must run.
set -euo pipefail

die() { echo "hil: ERROR: $*" >&2; exit 1; }
build=$(cd "${1:?usage: run-hil.sh BUILD_DIR SOURCE_DIR}" && pwd)
src=$(cd "${2:?usage: run-hil.sh BUILD_DIR SOURCE_DIR}" && pwd)
here=$src/tests/hil
out=$build/hil
cache=${OMNINAV_HIL_CACHE:-$out/cache}
timeout_s=${OMNINAV_HIL_TIMEOUT_S:-900}
mkdir -p "$out"

missing=()
for tool in qemu-system-x86_64 busybox cpio gzip modinfo depmod timeout ctest; do
  command -v "$tool" >/dev/null || missing+=("$tool")
done
[ "${#missing[@]}" -eq 0 ] || die "missing tools: ${missing[*]} (run etc/dev/install-deps.sh)"
for tool in ip candump cansend; do
  command -v "$tool" >/dev/null || die "'$tool' is missing from the host userland the guest uses (iproute2, can-utils)"
done

t0=$(date +%s)
kname=$("$here/prepare-kernel.sh" "$cache" | tail -n1)
kdir=$(cd "$cache/$kname" && pwd)
cp "$kdir/v4l2loopback/v4l2loopback.ko" "$out/v4l2loopback.ko"
"$here/make-initramfs.sh" "$kdir" "$kname" "$build" "$src" "$out/initrd.gz"
t1=$(date +%s)
echo "hil: kernel $kname ready in $((t1 - t0)) s; booting the VM (software emulation unless /dev/kvm works)"

accel=tcg
if [ -w /dev/kvm ] && [ -z "${OMNINAV_HIL_NO_KVM:-}" ]; then
  # /dev/kvm can be there and writable and still not run a guest (nested virtualisation the host
  # does not support): on such a machine the VM hung after the BIOS for the whole 900 s and the
  # test failed (2026-12-24). So probe first: a boot without the 9p shares, in which the guest's
  # init prints its first line, cannot mount the host root and powers off (~2 s under KVM).
  probe=$out/kvm-probe.log
  timeout -k 5 30 qemu-system-x86_64 -machine accel=kvm -cpu max -m 1024 -smp 2 -nographic \
    -no-reboot -nic none -kernel "$kdir/image/boot/vmlinuz-$kname" -initrd "$out/initrd.gz" \
    -append "console=ttyS0 quiet panic=-1 loglevel=4" </dev/null >"$probe" 2>&1 || true
  if grep -q "hil-guest: kernel" "$probe"; then
    accel=kvm
  else
    echo "hil: /dev/kvm did not boot the guest within 30 s (see $probe); software emulation"
  fi
fi
rm -f "$out/guest-exit-code"
set +e
timeout --foreground -k 10 "$timeout_s" qemu-system-x86_64 \
  -machine accel=$accel -cpu max -m 1024 -smp 2 -nographic -no-reboot -nic none \
  -kernel "$kdir/image/boot/vmlinuz-$kname" -initrd "$out/initrd.gz" \
  -append "console=ttyS0 quiet panic=-1 loglevel=4" \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  -virtfs "local,path=$build,mount_tag=build,security_model=none,multidevs=remap" \
  </dev/null 2>&1 | tee "$out/console.log"
qrc=${PIPESTATUS[0]}
set -e
t2=$(date +%s)
echo "hil: VM ran $((t2 - t1)) s (qemu exit $qrc); console log: $out/console.log"

[ "$qrc" -ne 124 ] || die "the VM did not finish within $timeout_s s"
marker=$(sed -n 's/.*OMNINAV-HIL-RESULT \([0-9]*\).*/\1/p' "$out/console.log" | tail -n1)
[ -n "$marker" ] || die "the guest never reported a result (see $out/console.log)"
if [ "$marker" -ge 100 ]; then die "the guest failed to set up (code $marker, see $out/console.log)"; fi
[ -f "$out/guest-exit-code" ] || die "the guest did not write $out/guest-exit-code"
rc=$(cat "$out/guest-exit-code")
[ "$rc" = "$marker" ] || die "exit code file ($rc) and console ($marker) disagree"
if [ "$rc" -ne 0 ]; then
  echo "hil: FAILED: the guest's ctest -L hil_guest exited $rc" >&2
  exit 1
fi
echo "hil: all hil_guest tests passed in the VM"
