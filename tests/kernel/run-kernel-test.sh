#!/usr/bin/env bash
# Runs the Linux backends' tests against a real kernel: boots Debian's own
# kernel under QEMU (software emulation, no KVM needed) with i2c-stub and
# gpio-sim, and with tests/kernel/module's two MPU-9150s with FIFOs, and runs
# BUILD_DIR/tests/kernel/omega_kernel_test inside it.
#
#   tests/kernel/run-kernel-test.sh [BUILD_DIR]      (default: build)
#
# BUILD_DIR must hold a native build (packaging/scripts/build.sh BUILD_DIR).
# Needs: qemu-system-x86, busybox-static, kmod, cpio, xz-utils and the headers of the
# kernel it boots, installed here when missing; the kernel image and the
# kernel source (for gpio-sim, which Debian does not build) are downloaded as
# packages into BUILD_DIR/kernel-test and unpacked there, never installed.
# Exit status 0 only when the guest reported that every test passed; on
# failure the guest's console and the test output are printed.
# docs/testing.md says how to read the log.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-build}" && pwd)
work="$build/kernel-test"
out="$work/out"
test_binary="$build/tests/kernel/omega_kernel_test"
[ "$(uname -m)" = x86_64 ] || { echo "kernel test: runs on an x86_64 host only" >&2; exit 1; }
[ -x "$test_binary" ] || {
  echo "kernel test: $test_binary is missing: build first (packaging/scripts/build.sh ${1:-build})" >&2
  exit 1
}

# The kernel Debian ships now: its ABI name and its package version.
current_abi() {
  apt-cache depends linux-image-amd64 2>/dev/null |
    awk '/Depends: linux-image-/ {sub("linux-image-", "", $2); print $2; exit}'
}
abi=$(current_abi)
if [ -z "$abi" ]; then  # a machine whose package lists were never fetched
  as_root=()
  [ "$(id -u)" -eq 0 ] || as_root=(sudo)
  "${as_root[@]}" apt-get update -qq
  abi=$(current_abi)
fi
[ -n "$abi" ] || { echo "kernel test: apt knows no linux-image-amd64 even after apt-get update" >&2; exit 1; }
version=$(apt-cache policy "linux-image-$abi" | awk '/Candidate:/ {print $2}')
series=$(echo "$abi" | cut -d. -f1,2)
echo "kernel test: Linux $abi ($version)"

"$src/packaging/scripts/apt-ensure.sh" "kernel test" qemu-system-x86 busybox-static kmod cpio xz-utils \
  "linux-headers-$abi"

mkdir -p "$work"
cd "$work"
kernel_dir="$work/linux-image-$version"
if [ ! -f "$kernel_dir/boot/vmlinuz-$abi" ]; then
  rm -rf "$kernel_dir" ./linux-image-*.deb
  apt-get download "linux-image-$abi=$version"
  dpkg-deb -x linux-image-"$abi"_*.deb "$kernel_dir"
  rm -f linux-image-*.deb
  # Debian 13's kernel packages put the modules under usr/lib/modules (Debian
  # 12's under lib/modules); depmod -b and modprobe -d look under lib/.
  if [ ! -e "$kernel_dir/lib" ] && [ -d "$kernel_dir/usr/lib/modules" ]; then
    ln -s usr/lib "$kernel_dir/lib"
  fi
  # The package leaves modules.dep to its postinst: make it here.
  depmod -b "$kernel_dir" "$abi"
fi

# gpio-sim, out of tree, from the matching source. Debian's kernel lacks
# CONFIG_IRQ_SIM too, so irq_sim.c goes into the same module; irq_to_desc()
# is not exported, and generic_handle_irq() does the same for it.
module_dir="$work/gpio-sim-$version"
if [ ! -f "$module_dir/gpio-sim.ko" ]; then
  rm -rf "$module_dir" ./linux-source-*.deb
  apt-get download "linux-source-$series=$version"
  dpkg-deb --fsys-tarfile linux-source-"$series"_*.deb |
    tar -xO "./usr/src/linux-source-$series.tar.xz" |
    tar -xJ "linux-source-$series/drivers/gpio/gpio-sim.c" "linux-source-$series/drivers/gpio/gpiolib.h" \
      "linux-source-$series/kernel/irq/irq_sim.c"
  rm -f linux-source-*.deb
  mkdir -p "$module_dir"
  cp "linux-source-$series/drivers/gpio/gpio-sim.c" "$module_dir/gpio-sim-core.c"
  cp "linux-source-$series/drivers/gpio/gpiolib.h" "$module_dir/"
  sed 's/handle_simple_irq(irq_to_desc(irqnum))/generic_handle_irq(irqnum)/' \
    "linux-source-$series/kernel/irq/irq_sim.c" > "$module_dir/irq_sim.c"
  grep -q 'generic_handle_irq(irqnum)' "$module_dir/irq_sim.c" ||
    { echo "kernel test: irq_sim.c changed; adapt the patch in $0" >&2; exit 1; }
  rm -rf "linux-source-$series"
  printf 'obj-m += gpio-sim.o\ngpio-sim-objs := gpio-sim-core.o irq_sim.o\n' > "$module_dir/Kbuild"
  make -s -C "/usr/src/linux-headers-$abi" M="$module_dir" modules
fi

# The two MPU-9150s with FIFOs (tests/kernel/module), built each run: it is
# small, and its source is the project's. Its register addresses are the
# driver's register map's, turned into C defines.
chips_dir="$work/omega-mpu9150-sim"
rm -rf "$chips_dir"
mkdir -p "$chips_dir"
cp "$src/tests/kernel/module/omega-mpu9150-sim.c" "$chips_dir/"
perl -0777 -ne 'while (/^inline constexpr [\w:]+ (k\w+)\s*=\s*(0x[0-9A-Fa-f]+|\d+);/mg) { print "#define $1 $2\n" }' \
  "$src/drivers/mpu9150/mpu9150_registers.hpp" > "$chips_dir/mpu9150_registers.h"
grep -q kRegFifoRw "$chips_dir/mpu9150_registers.h" ||
  { echo "kernel test: no register addresses taken from mpu9150_registers.hpp; adapt $0" >&2; exit 1; }
echo 'obj-m += omega-mpu9150-sim.o' > "$chips_dir/Kbuild"
make -s -C "/usr/src/linux-headers-$abi" M="$chips_dir" modules

# The initramfs: static busybox, the modules in load order, init and its settings.
initramfs="$work/initramfs"
rm -rf "$initramfs"
mkdir -p "$initramfs"/{bin,dev,proc,sys,out,mnt/root,modules}
cp /bin/busybox "$initramfs/bin/busybox"
cp "$src/tests/kernel/guest/init" "$initramfs/init"
for module in virtio_pci 9pnet_virtio 9p i2c-dev i2c-stub configfs; do
  modprobe -d "$kernel_dir" -S "$abi" --show-depends "$module" | awk '$1 == "insmod" {print $2}'
done | awk '!seen[$0]++' > "$work/modules.list"
# Debian 13 compresses its modules with xz, which busybox's insmod cannot read.
while read -r ko; do
  name=$(basename "$ko")
  case $name in
    *.ko.xz) name=${name%.xz}; xz -dc "$ko" > "$initramfs/modules/$name" ;;
    *) cp "$ko" "$initramfs/modules/" ;;
  esac
  echo "$name" >> "$initramfs/modules/order"
done < "$work/modules.list"
cp "$module_dir/gpio-sim.ko" "$initramfs/modules/"
echo gpio-sim.ko >> "$initramfs/modules/order"
cp "$chips_dir/omega-mpu9150-sim.ko" "$initramfs/modules/"
echo omega-mpu9150-sim.ko >> "$initramfs/modules/order"
rm -rf "$out"
mkdir -p "$out"
cat > "$initramfs/omega.env" <<ENV
OMEGA_OUT='$out'
OMEGA_TEST='$test_binary'
ENV
(cd "$initramfs" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/initramfs.gz"

echo "kernel test: booting the guest (console: $out/console.log)"
status=0
timeout 900 qemu-system-x86_64 -accel tcg -smp 2 -m 1024 -nodefaults -no-reboot \
  -display none -monitor none -serial "file:$out/console.log" \
  -kernel "$kernel_dir/boot/vmlinuz-$abi" -initrd "$work/initramfs.gz" \
  -append 'console=ttyS0 quiet panic=-1' \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  -virtfs "local,path=$out,mount_tag=out,security_model=none,multidevs=remap" || status=$?

result=$(cat "$out/rc" 2>/dev/null || echo "none")
[ -f "$out/kernel-test.log" ] && cat "$out/kernel-test.log"
if [ "$result" != 0 ]; then
  echo "kernel test: FAILED (guest result: $result, qemu exit status: $status); the guest's console:" >&2
  cat "$out/console.log" >&2 || true
  exit 1
fi
echo "kernel test: passed"
