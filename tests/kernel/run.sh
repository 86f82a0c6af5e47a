#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs test programs inside Debian's kernel under qemu-system-x86_64 (software emulation:
# no KVM needed), against real kernel subsystems: vivid (V4L2 capture), vimc (a camera
# pipeline, through libcamera), gpio-sim (GPIO chips; it and vimc built by
# scripts/test-kernel.sh), bochs (KMS on qemu's standard VGA) and a USB HID gadget on
# dummy_hcd (the DLPC350). The
# guest is a busybox initramfs holding the programs and the libraries they load; its init
# loads the modules, runs every program and powers off. A program that fails, skips a test or never reports fails the run.
#
#   run.sh --kernel DIR --work DIR PROGRAM...
# Exit status: 0 all passed, 1 a failure, 77 the kernel is not fetched (CI=true: 1).
set -euo pipefail

kernel="" work=""
while [ $# -gt 0 ]; do
  case "$1" in
    --kernel) kernel=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[ -n "$kernel" ] && [ -n "$work" ] && [ $# -gt 0 ] || { echo "usage: run.sh --kernel DIR --work DIR PROGRAM..." >&2; exit 2; }

missing=""
[ -f "$kernel/ready" ] && [ -f "$kernel/vimc/vimc.ko" ] || missing="the test kernel ($kernel: run scripts/test-kernel.sh)"
# libcamera's vimc pipeline needs its IPA module (package libcamera-ipa), signed or not.
ipa_dir="$(pkg-config --variable=libdir libcamera 2>/dev/null || true)/libcamera"
[ -f "$ipa_dir/ipa_vimc.so" ] || missing="${missing:+$missing, }libcamera's vimc IPA module ($ipa_dir/ipa_vimc.so: libcamera-ipa)"
for tool in qemu-system-x86_64 busybox cpio depmod; do
  command -v "$tool" >/dev/null || missing="${missing:+$missing, }$tool (scripts/install-deps.sh)"
done
if [ -n "$missing" ]; then
  echo "kernel tests cannot run: missing $missing"
  if [ "${CI:-}" = true ]; then exit 1; fi
  exit 77
fi

abi=$(cat "$kernel/ready")
root="$work/root"
rm -rf "$root" && mkdir -p "$root"/{bin,dev,proc,sys,tmp,t} "$root/lib/modules/$abi/extra"
cp "$(command -v busybox)" "$root/bin/busybox"

# Modules with everything they depend on, from the image's own modules.dep.
mods="$kernel/image/lib/modules/$abi"
need=(kernel/drivers/media/test-drivers/vivid/vivid.ko kernel/fs/configfs/configfs.ko
      kernel/drivers/gpu/drm/tiny/bochs.ko kernel/drivers/usb/gadget/udc/dummy_hcd.ko
      kernel/drivers/usb/gadget/function/usb_f_hid.ko)
declare -A seen=()
while [ ${#need[@]} -gt 0 ]; do
  m=${need[0]}; need=("${need[@]:1}")
  [ -n "${seen[$m]:-}" ] && continue
  seen[$m]=1
  mkdir -p "$root/lib/modules/$abi/$(dirname "$m")"
  cp "$mods/$m" "$root/lib/modules/$abi/$m"
  for d in $(awk -v m="$m:" '$1 == m { $1 = ""; print }' "$mods/modules.dep"); do need+=("$d"); done
done
cp "$mods"/modules.{order,builtin,builtin.modinfo} "$root/lib/modules/$abi/" 2>/dev/null || true
cp "$kernel/gpio-sim/gpio-sim.ko" "$kernel/vimc/vimc.ko" "$root/lib/modules/$abi/extra/"
depmod -b "$root" "$abi"

# The programs and every shared library they load, at the same paths.
for prog in "$@"; do
  cp "$prog" "$root/t/"
  for lib in $(ldd "$prog" | awk '/=> \// { print $3 } /^\t\/.*ld-linux/ { print $1 }'); do
    mkdir -p "$root$(dirname "$lib")"
    [ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
  done
done

# libcamera's vimc IPA module, its signature, its configuration and what it loads.
mkdir -p "$root$ipa_dir" "$root/usr/share/libcamera/ipa"
cp "$ipa_dir"/ipa_vimc.so* "$root$ipa_dir/"
cp -r /usr/share/libcamera/ipa/vimc "$root/usr/share/libcamera/ipa/"
for lib in $(ldd "$ipa_dir/ipa_vimc.so" | awk '/=> \// { print $3 }'); do
  mkdir -p "$root$(dirname "$lib")"
  [ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
done

cat > "$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
modprobe configfs && mount -t configfs none /sys/kernel/config
modprobe vivid n_devs=1 node_types=0x1 || echo "SHERD-GUEST: modprobe vivid failed"
modprobe gpio-sim || echo "SHERD-GUEST: modprobe gpio-sim failed"
modprobe bochs || echo "SHERD-GUEST: modprobe bochs failed"
modprobe dummy_hcd && modprobe usb_f_hid || echo "SHERD-GUEST: USB gadget modules failed"
modprobe vimc || echo "SHERD-GUEST: modprobe vimc failed"
# No udevd here: libcamera lists only the media and video devices udev has seen, so each
# gets the record udevd would have written.
mkdir -p /run/udev/data
for d in /sys/bus/media/devices/* /sys/class/video4linux/*; do
  [ -f "$d/dev" ] && echo "I:1" > "/run/udev/data/c$(cat "$d/dev")"
done
cd /tmp
echo
for t in /t/*; do
  n=${t##*/}
  echo "SHERD-GUEST-BEGIN $n"
  "$t" --gtest_color=no
  echo "SHERD-GUEST-END $n rc=$?"
done
poweroff -f
INIT
chmod +x "$root/init"
# Not compressed: the emulated CPU would take half a minute to unpack it.
(cd "$root" && find . | cpio -o -H newc --quiet) > "$work/initrd.cpio"

log="$work/guest.log"
echo "booting $abi with $# test programs ($(du -h "$work/initrd.cpio" | cut -f1) initramfs); log: $log"
timeout 900 qemu-system-x86_64 -accel tcg -cpu max -smp 1 -m 2048 -nographic -no-reboot \
  -kernel "$kernel/vmlinuz" -initrd "$work/initrd.cpio" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init" </dev/null >"$log" 2>&1 || true
tr -d '\r' <"$log" >"$log.txt"
cat "$log.txt"

status=0
for prog in "$@"; do
  n=$(basename "$prog")
  end=$(grep -a "^SHERD-GUEST-END $n " "$log.txt" || true)
  body=$(sed -n "/SHERD-GUEST-BEGIN $n\$/,/^SHERD-GUEST-END $n /p" "$log.txt")  # the console may prefix the first
  if [ -z "$end" ]; then
    echo "FAIL $n: never finished in the guest"; status=1
  elif [ "${end##*rc=}" != 0 ]; then
    echo "FAIL $n: exit status ${end##*rc=}"; status=1
  elif grep -q '^\[  SKIPPED \]' <<<"$body"; then
    echo "FAIL $n: tests skipped inside the guest:"; grep '^\[  SKIPPED \]' <<<"$body"; status=1
  elif ! grep -q '^\[  PASSED  \]' <<<"$body"; then
    echo "FAIL $n: no tests ran"; status=1
  else
    echo "PASS $n: $(grep '^\[  PASSED  \]' <<<"$body")"
  fi
done
exit $status
