#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Fetches the kernel the hardware backends are tested against (tests/kernel/run.sh):
# Debian 12's own 6.1 kernel with its modules (vivid, dummy_hcd, bochs ...), and builds the
# two simulators Debian does not ship as modules, gpio-sim and vimc, out of tree from
# Debian's kernel source against the matching headers. Everything lands in DIR (default
# build/test-kernel); a second run does nothing. Needs apt (root or sudo) for the headers.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=$(realpath -m "${1:-build/test-kernel}")
[ -f "$dir/ready" ] && [ -f "$dir/vimc/vimc.ko" ] && exit 0
mkdir -p "$dir" && cd "$dir"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

# The newest 6.1 ABI the archive has an image for (headers come from the same upload).
abi=$(apt-cache search --names-only '^linux-image-6\.1\.0-[0-9]+-amd64$' | awk '{print $1}' |
      sed -E 's/^linux-image-(6\.1\.0-[0-9]+-amd64)$/\1/' | sort -V | tail -1)
[ -n "$abi" ] || { echo "test-kernel: no linux-image-6.1.0-*-amd64 in the apt lists (apt-get update?)" >&2; exit 1; }
echo "test kernel: $abi"
if ! dpkg-query -W -f='${Status}' "linux-headers-$abi" 2>/dev/null | grep -q "install ok installed"; then
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "linux-headers-$abi" >/dev/null
fi
rm -f ./*.deb
apt-get download -q "linux-image-$abi" linux-source-6.1 >/dev/null
rm -rf image && dpkg-deb -x linux-image-*.deb image
cp "image/boot/vmlinuz-$abi" vmlinuz
depmod -b image "$abi"  # the package leaves modules.dep to its postinst

# gpio-sim and the irq simulator it needs (not built into Debian's kernel). irq_to_desc()
# is not exported to modules, so its one use goes through generic_handle_irq() instead.
rm -rf gpio-sim && mkdir gpio-sim
dpkg-deb --fsys-tarfile linux-source-6.1_*.deb | tar -xO ./usr/src/linux-source-6.1.tar.xz |
  tar -xJ -C gpio-sim --strip-components=3 linux-source-6.1/drivers/gpio/gpio-sim.c \
    linux-source-6.1/drivers/gpio/gpiolib.h linux-source-6.1/kernel/irq/irq_sim.c
mv gpio-sim/gpio-sim.c gpio-sim/gpio-sim-core.c
sed -i 's/handle_simple_irq(irq_to_desc(irqnum))/generic_handle_irq(irqnum)/' gpio-sim/irq_sim.c
grep -q 'generic_handle_irq(irqnum)' gpio-sim/irq_sim.c || { echo "test-kernel: irq_sim.c changed; patch it by hand" >&2; exit 1; }
printf 'obj-m := gpio-sim.o\ngpio-sim-y := gpio-sim-core.o irq_sim.o\n' > gpio-sim/Kbuild
make -s -C "/usr/src/linux-headers-$abi" M="$dir/gpio-sim" modules >/dev/null

# vimc, the virtual camera pipeline libcamera's vimc handler drives (not built into
# Debian's kernel either); everything it needs is.
rm -rf vimc && mkdir vimc
dpkg-deb --fsys-tarfile linux-source-6.1_*.deb | tar -xO ./usr/src/linux-source-6.1.tar.xz |
  tar -xJ -C vimc --strip-components=5 linux-source-6.1/drivers/media/test-drivers/vimc
sed -i 's/^obj-$(CONFIG_VIDEO_VIMC)/obj-m/' vimc/Makefile
grep -q '^obj-m' vimc/Makefile || { echo "test-kernel: vimc's Makefile changed; adapt it by hand" >&2; exit 1; }
make -s -C "/usr/src/linux-headers-$abi" M="$dir/vimc" modules >/dev/null
rm -f ./*.deb
echo "$abi" > ready
echo "test kernel ready in $dir"
