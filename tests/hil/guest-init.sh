#!/bin/busybox sh
# /init of the HIL VM (built into the initramfs by make-initramfs.sh; runs as PID 1 in the guest).
#
# Loads the kernel modules, mounts the host's root (read-only 9p) and the build folder (writable
# 9p) at the same paths, chroots into the host userland and runs tests/hil/guest-run.sh there.
# The result leaves through the build folder (hil/guest-exit-code) and the serial console
# ("OMNINAV-HIL-RESULT <code>"). Always ends with poweroff; a failure before the tests ran is
# reported with code 100 + the step that failed.
/bin/busybox mkdir -p /bin /sbin /usr/bin /usr/sbin
/bin/busybox --install -s
export PATH=/bin:/sbin:/usr/bin:/usr/sbin

result() {
  echo "OMNINAV-HIL-RESULT $1"
  sync
  poweroff -f
}
fail() { echo "hil-guest: ERROR: $2"; result "$1"; }

mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
. /etc/omninav-hil.conf
echo "hil-guest: kernel $(uname -r), loading modules"

# vivid: one instance, video capture node only (/dev/video0), webcam input by default.
VIVID_ARGS="n_devs=1 node_types=0x1"
while read -r m; do
  args=""
  [ "$m" = vivid ] && args=$VIVID_ARGS
  insmod "/modules/$m.ko" $args || fail 101 "insmod $m failed"
done </modules/order
# Two loopback devices (/dev/video9, /dev/video10): a single camera and a stereo pair.
LOOPBACK_ARGS="devices=2 video_nr=9,10 exclusive_caps=0,0 card_label=omninav-loop-a,omninav-loop-b"
insmod /modules/v4l2loopback.ko $LOOPBACK_ARGS || fail 101 "insmod v4l2loopback failed"

b=$OMNINAV_HIL_BUILD_DIR
opts=trans=virtio,version=9p2000.L,msize=262144
mount -t 9p -o "$opts,ro,cache=loose" hostroot /host || fail 102 "cannot mount the host root"
# The checkout may live under a place that gets a tmpfs below (CI clones anywhere, /tmp and /root
# included): keep a view of the source folder outside /host before those mounts hide it.
s=$OMNINAV_HIL_SOURCE_DIR
mkdir -p /keep-src && mount -o bind "/host$s" /keep-src || fail 102 "cannot keep the source folder $s"
mount -t proc proc /host/proc
mount -t sysfs sysfs /host/sys
mount -t devtmpfs devtmpfs /host/dev
mkdir -p /host/dev/pts /host/dev/shm
mount -t devpts devpts /host/dev/pts
for d in /dev/shm /tmp /run /var/tmp /root; do mount -t tmpfs tmpfs "/host$d" || fail 102 "tmpfs $d"; done
# Source and build back at their own paths (mkdir only matters on a tmpfs; elsewhere they exist).
mkdir -p "/host$s" "/host$b"
mount -o bind /keep-src "/host$s" || fail 102 "cannot show the source folder $s"
mount -t 9p -o "$opts,cache=mmap" build "/host$b" || fail 102 "cannot mount the build folder $b"
# Debian's unpacked modules at the usual place, so `modprobe` works inside the chroot.
if [ -d "/host/usr/lib/modules/$OMNINAV_HIL_KVER" ]; then
  mount -o bind,ro "/host$OMNINAV_HIL_KERNEL_DIR/image/lib/modules/$OMNINAV_HIL_KVER" \
    "/host/usr/lib/modules/$OMNINAV_HIL_KVER" || echo "hil-guest: warning: no modprobe tree"
fi

export OMNINAV_HIL_GUEST=1
export OMNINAV_HIL_V4L2LOOPBACK_KO="$b/hil/v4l2loopback.ko"
export OMNINAV_HIL_V4L2LOOPBACK_ARGS="$LOOPBACK_ARGS"
export OMNINAV_HIL_CTEST_ARGS
export HOME=/root
chroot /host /bin/bash "$OMNINAV_HIL_SOURCE_DIR/tests/hil/guest-run.sh" "$b"
rc=$?
result "$rc"
