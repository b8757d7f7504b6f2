#!/usr/bin/env bash
# `cmake --install` puts binaries, config, units and worlds in the right places, and (with --deb)
# `cpack -G DEB` builds a package holding them.
#   check_install.sh BUILD_DIR PREFIX SYSCONFDIR UNITDIR [--deb]
set -euo pipefail
build=$1 prefix=$2 sysconf=$3 unitdir=$4 mode=${5:-}
work=$(mktemp -d /tmp/omninav-install-XXXXXX)
trap 'rm -rf "$work"' EXIT
DESTDIR="$work/root" cmake --install "$build" >/dev/null
r="$work/root"
files=("$prefix/sbin/omninavd" "$prefix/bin/omninav" "$prefix/bin/omninav-bench"
       "$unitdir/omninavd.service" "$unitdir/omninavd.socket" "$prefix/lib/sysusers.d/omninav.conf"
       "$sysconf/omninav/omninav.toml" "$sysconf/omninav/omninav-sim.toml"
       "$prefix/share/omninav/worlds/apartment.json")
for f in "${files[@]}"; do
  [ -e "$r$f" ] || { echo "missing after install: $f"; (cd "$r" && find . | sort); exit 1; }
done
[ -x "$r$prefix/sbin/omninavd" ] && [ -x "$r$prefix/bin/omninav" ]
grep -q "^ExecStart=$prefix/sbin/omninavd --config $sysconf/omninav/omninav.toml\$" \
  "$r$unitdir/omninavd.service" || { echo "ExecStart does not match the layout"; exit 1; }
# The installed daemon finds its config and the installed worlds by itself.
"$r$prefix/sbin/omninavd" --help | grep -q "$sysconf/omninav/omninav.toml"
echo "install layout OK"
if [ "$mode" = "--deb" ]; then
  (cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/pkg" >/dev/null)
  deb=$(ls "$work"/pkg/*.deb)
  dpkg-deb -c "$deb" > "$work/list"
  for f in "${files[@]}"; do
    grep -q " \.$f\$" "$work/list" || { echo "missing in $deb: $f"; cat "$work/list"; exit 1; }
  done
  dpkg-deb -I "$deb" | grep -E " (Package|Version|Depends):"
  dpkg-deb -I "$deb" conffiles
  echo "package OK: $(basename "$deb")"
fi
