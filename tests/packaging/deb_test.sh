#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the Debian packages from a build tree and checks what is in them: the programs, the
# scan service (which systemd must accept), the user and device rules, the maintainer
# script, the architecture and the library dependencies; then runs the packaged program.
# Usage: deb_test.sh BUILD_DIR [ARCH [EMULATOR...]]: a cross build's packages are for ARCH,
# and its program runs through EMULATOR; it builds no host tool, so there is no sherd package.
set -euo pipefail
build=$1
arch=${2:-$(dpkg --print-architecture)}
emulator=("${@:3}")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cpack -G DEB --config "$build/CPackConfig.cmake" -B "$out" > "$out/cpack.log" 2>&1 || { cat "$out/cpack.log"; fail "cpack"; }
scan=$(ls "$out"/sherd-scan_*_"$arch".deb 2>/dev/null) || fail "no sherd-scan_*_$arch.deb in: $(ls "$out")"
host=""
if grep -q 'CPACK_COMPONENTS_ALL ".*host' "$build/CPackConfig.cmake"; then
  host=$(ls "$out"/sherd_*_"$arch".deb 2>/dev/null) || fail "no sherd_*_$arch.deb in: $(ls "$out")"
fi

contents=$(dpkg-deb -c "$scan")
for f in ./usr/bin/sherd-scan ./usr/lib/systemd/system/sherd-scan@.service \
         ./usr/lib/systemd/system/sherd-scan-serve.service ./usr/lib/sysusers.d/sherd.conf \
         ./usr/lib/udev/rules.d/60-sherd.rules; do
  grep -q " $f\$" <<< "$contents" || fail "sherd-scan package lacks $f"
done
if [ -n "$host" ]; then
  grep -q " ./usr/bin/sherd\$" <<< "$(dpkg-deb -c "$host")" || fail "sherd package lacks /usr/bin/sherd"
  grep -q "sherd-scan" <<< "$(dpkg-deb -c "$host")" && fail "the host package carries the rig's program"
fi

[ "$(dpkg-deb -f "$scan" Package)" = sherd-scan ] || fail "package name"
[ "$(dpkg-deb -f "$scan" Architecture)" = "$arch" ] || fail "architecture $(dpkg-deb -f "$scan" Architecture)"
depends=$(dpkg-deb -f "$scan" Depends)
for lib in libc6 libgpiod2 libopencv libcamera0; do
  grep -q "$lib" <<< "$depends" || fail "Depends lacks $lib: $depends"
done
dpkg-deb -I "$scan" postinst > /dev/null || fail "no postinst"

root="$out/root"
dpkg-deb -x "$scan" "$root"
machine=$(readelf -h "$root/usr/bin/sherd-scan" | sed -n 's/^ *Machine: *//p')
case "$arch:$machine" in
  arm64:AArch64 | amd64:*X86-64) ;;
  *) fail "the packaged sherd-scan is built for $machine, the package says $arch" ;;
esac
help=$("${emulator[@]}" "$root/usr/bin/sherd-scan" scan --help) || fail "the packaged sherd-scan does not run"
grep -q -- "--continue" <<< "$help" || fail "the packaged sherd-scan has no --continue"
"${emulator[@]}" "$root/usr/bin/sherd-scan" serve --help > /dev/null || fail "the packaged sherd-scan has no serve"
# systemd reads the unit as it would on the rig (an instance of the template), with the
# program's path pointed at the extracted one.
units="$out/units"
mkdir -p "$units"
sed "s|/usr/bin/sherd-scan|$root/usr/bin/sherd-scan|" "$root/usr/lib/systemd/system/sherd-scan@.service" \
  > "$units/sherd-scan@.service"
grep -q -- "--continue" "$units/sherd-scan@.service" || fail "the service does not resume"
ln -s sherd-scan@.service "$units/sherd-scan@test.service"
sed "s|/usr/bin/sherd-scan|$root/usr/bin/sherd-scan|" "$root/usr/lib/systemd/system/sherd-scan-serve.service" \
  > "$units/sherd-scan-serve.service"
if command -v systemd-analyze > /dev/null; then
  verify=$(systemd-analyze verify "$units/sherd-scan@test.service" "$units/sherd-scan-serve.service" 2>&1) ||
    fail "systemd-analyze verify: $verify"
  [ -z "$verify" ] || fail "systemd-analyze verify: $verify"
else
  echo "systemd-analyze not found: the unit was not verified"
  [ "${CI:-}" = true ] && fail "systemd-analyze is missing (scripts/install-deps.sh installs it)"
  exit 77
fi
echo "packages: $(basename "$scan") ${host:+$(basename "$host")}; Depends: $depends"
