#!/usr/bin/env bash
# hil_guest test: the VM offers what the other HIL tests rely on — vcan0 up, vivid at /dev/video0,
# the two v4l2loopback devices, can-utils from the host userland, and a frame crossing vcan0.
set -euo pipefail
fail() { echo "hil_guest_env: FAILED: $*" >&2; exit 1; }
[ "${OMNINAV_HIL_GUEST:-}" = 1 ] || fail "not inside the HIL VM (run the 'hil' test instead)"
ip -details link show vcan0 | grep -q vcan || fail "vcan0 missing"
ip link show vcan0 | grep -q 'state UNKNOWN\|UP' || fail "vcan0 not up"
for d in /dev/video0 /dev/video9 /dev/video10; do [ -c "$d" ] || fail "$d missing"; done
grep -q vivid /sys/class/video4linux/video0/name || fail "/dev/video0 is not vivid"
[ -f "${OMNINAV_HIL_V4L2LOOPBACK_KO:-}" ] || fail "OMNINAV_HIL_V4L2LOOPBACK_KO not set or missing"
command -v candump >/dev/null && command -v cansend >/dev/null || fail "can-utils missing"
# A frame across vcan0: the receiver is bound before the sender sends, so no waiting is needed.
python3 - <<'PY' || fail "no frame crossed vcan0"
import socket, struct
rx = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
rx.bind(("vcan0",))
rx.settimeout(5.0)
tx = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
tx.bind(("vcan0",))
tx.send(struct.pack("=IB3x8s", 0x123, 4, b"\xde\xad\xbe\xef"))
can_id, dlc, data = struct.unpack("=IB3x8s", rx.recv(16))
assert (can_id, dlc, data[:4]) == (0x123, 4, b"\xde\xad\xbe\xef"), (can_id, dlc, data)
PY
echo "hil_guest_env: ok ($(uname -r), $(cat /sys/class/video4linux/video9/name))"
