#!/usr/bin/env bash
# Runs a command inside a small Linux VM that has SocketCAN: for hosts whose kernel lacks CAN (AF_CAN fails
# with errno 97). Usage: bash .ci/vm-test.sh [--] COMMAND..., or --prepare alone to install and cache only.
#
# The guest is Debian's stock kernel (linux-image-amd64's version, downloaded, never installed) with a busybox
# initramfs, under qemu-system-x86_64 -accel tcg. It mounts the host's / read-only over 9p under an overlay
# (tmpfs upper, so writes succeed and are thrown away), chroots into it, loads can, can-raw and vcan, brings up
# vcan0 and vcan1 (mtu 72: CAN FD) with the host's /usr/sbin/ip, and runs COMMAND as root in the repository root
# with the host's PATH: host-built binaries and can-utils run as they are, nothing is rebuilt. The command's
# stdout and stderr come out on stdout (the serial console); the script exits with the command's exit status.
# The kernel, modules and initramfs are cached in target/vm/, so a second run only boots.
#
# Environment: VM_TEST_TIMEOUT (seconds for the whole boot and run, default 600), VM_TEST_MEM (MiB, default 1024).
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
# --prepare: install the host packages and cache the guest, and run nothing (so that a run in the background
# does not meet another script's apt-get).
prepare=
[[ ${1:-} == --prepare ]] && prepare=1 && shift
[[ ${1:-} == -- ]] && shift
if [[ $# -eq 0 && -z $prepare ]]; then
  echo "usage: bash .ci/vm-test.sh --prepare | [--] COMMAND..." >&2
  exit 2
fi
timeout_s=${VM_TEST_TIMEOUT:-600}
mem=${VM_TEST_MEM:-1024}
cache=$repo/target/vm
mkdir -p "$cache"

# --- host packages -------------------------------------------------------------------------------------------
need=()
command -v qemu-system-x86_64 >/dev/null || need+=(qemu-system-x86)
dpkg-query -W -f='${Status}' busybox-static 2>/dev/null | grep -q 'ok installed' || need+=(busybox-static)
command -v candump >/dev/null || need+=(can-utils)
[[ -x /usr/sbin/ip ]] || need+=(iproute2)
command -v xz >/dev/null || need+=(xz-utils)
apt_updated=
if [[ ${#need[@]} -gt 0 ]]; then
  echo "vm-test: installing ${need[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt_updated=1
  apt-get install -y -qq "${need[@]}" >/dev/null
fi

# --- kernel, modules, initramfs (cached) ---------------------------------------------------------------------
# Guest modules, in the order given; their dependencies are added from modules.dep.
want_modules=(virtio_pci 9pnet_virtio 9p overlay can-raw vcan)

exec 9>"$cache/.lock"
flock 9
if [[ ! -s $cache/kernel-version ]]; then
  export DEBIAN_FRONTEND=noninteractive
  [[ -n $apt_updated ]] || apt-get update -qq
  pkg=$(apt-cache depends linux-image-amd64 | awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }')
  if [[ -z $pkg ]]; then
    echo "vm-test: cannot tell which kernel package linux-image-amd64 depends on" >&2
    exit 1
  fi
  echo "vm-test: fetching $pkg (once; cached in target/vm)" >&2
  dl=$(mktemp -d "$cache/dl.XXXXXX")
  (cd "$dl" && apt-get download -q "$pkg" >/dev/null 2>&1)
  rm -rf "$cache/${pkg#linux-image-}"
  dpkg-deb -x "$dl"/"$pkg"_*.deb "$cache/${pkg#linux-image-}"
  rm -rf "$dl"
  echo "${pkg#linux-image-}" >"$cache/kernel-version"
fi
kver=$(cat "$cache/kernel-version")
kroot=$cache/$kver
moddir=$kroot/lib/modules/$kver

# The uncompressed vmlinux boots a few seconds faster under TCG than the bzImage (no decompression); the kernel
# has PVH, so QEMU loads the ELF directly. The bzImage is the fallback.
kernel=$kroot/boot/vmlinuz-$kver
if [[ ! -s $kroot/vmlinux ]]; then
  for magic in '\xfd7zXZ\x00:xz -dc' '\x1f\x8b\x08:gzip -dc' '\x28\xb5\x2f\xfd:zstd -dcq'; do
    off=$(LC_ALL=C grep -obUaP "${magic%%:*}" "$kernel" 2>/dev/null | head -1 | cut -d: -f1) || true
    [[ -n $off ]] || continue
    tail -c +$((off + 1)) "$kernel" | ${magic#*:} >"$kroot/vmlinux.tmp" 2>/dev/null || true
    if [[ $(head -c 4 "$kroot/vmlinux.tmp" | od -An -tx1 | tr -d ' ') == 7f454c46 ]]; then
      mv "$kroot/vmlinux.tmp" "$kroot/vmlinux"
      break
    fi
  done
  rm -f "$kroot/vmlinux.tmp"
fi
[[ -s $kroot/vmlinux ]] && kernel=$kroot/vmlinux

# /init of the guest. Everything it prints before the start marker is boot noise and is dropped.
read -r -d '' guest_init <<'EOF' || true
#!/bin/busybox sh
/bin/busybox mkdir -p /proc /sys /dev /lower /rw /newroot
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
fail() { echo "vm-test guest: $*"; /bin/busybox poweroff -f; }
for m in $(/bin/busybox cat /modules.list); do
  /bin/busybox insmod "/modules/$m" || fail "insmod $m failed"
done
/bin/busybox mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=262144,cache=loose hostroot /lower \
  || fail "cannot mount the host root over 9p"
/bin/busybox mount -t tmpfs -o mode=0755 rw /rw
/bin/busybox mkdir -p /rw/upper /rw/work
/bin/busybox mount -t overlay -o lowerdir=/lower,upperdir=/rw/upper,workdir=/rw/work overlay /newroot \
  || fail "cannot mount the overlay"
/bin/busybox mount -t proc proc /newroot/proc
/bin/busybox mount -t sysfs sys /newroot/sys
/bin/busybox mount -t devtmpfs dev /newroot/dev
/bin/busybox mkdir -p /newroot/dev/pts /newroot/dev/shm
/bin/busybox mount -t devpts devpts /newroot/dev/pts
/bin/busybox mount -t tmpfs tmp /newroot/dev/shm
# /tmp stays the overlay's: a repository (or CI clone) under the host's /tmp must stay visible.
/bin/busybox mount -t tmpfs run /newroot/run
for i in vcan0 vcan1; do
  /bin/busybox chroot /newroot /usr/sbin/ip link add dev $i type vcan || fail "cannot add $i"
  /bin/busybox chroot /newroot /usr/sbin/ip link set dev $i mtu 72 up || fail "cannot bring up $i"
done
/bin/busybox chroot /newroot /usr/sbin/ip link set dev lo up
script=$(/bin/busybox sed -n 's/.*vmtest\.script=\([^ ]*\).*/\1/p' /proc/cmdline)
[ -f "/newroot$script" ] || fail "no command script $script"
/bin/busybox stty -onlcr 2>/dev/null
echo "@@vm-test-start@@"
/bin/busybox chroot /newroot /bin/bash "$script" </dev/null
echo "@@vm-test-exit=$?@@"
/bin/busybox poweroff -f
EOF

want_list=""
declare -A seen=()
add_module() { # $1: path relative to $moddir, from modules.dep; its dependencies first
  local m=$1 d
  [[ -n ${seen[$m]:-} ]] && return
  seen[$m]=1
  for d in $(awk -v m="$m:" '$1 == m { $1 = ""; print; exit }' "$moddir/modules.dep"); do add_module "$d"; done
  want_list+="$m"$'\n'
}
key=$( (echo "$guest_init"; echo "${want_modules[*]}"; sha256sum /bin/busybox) | sha256sum | cut -c1-16)
initrd=$kroot/initramfs-$key.cpio
if [[ ! -s $initrd ]]; then
  echo "vm-test: building the guest initramfs (once)" >&2
  [[ -s $moddir/modules.dep ]] || busybox depmod -b "$kroot" "$kver"
  for name in "${want_modules[@]}"; do
    path=$(awk -F: -v n="/$name.ko" 'index($1, n) == length($1) - length(n) + 1 { print $1; exit }' "$moddir/modules.dep")
    if [[ -z $path ]]; then
      echo "vm-test: module $name not found in $kver" >&2
      exit 1
    fi
    add_module "$path"
  done
  ir=$(mktemp -d "$cache/initramfs.XXXXXX")
  mkdir -p "$ir/bin" "$ir/modules"
  cp /bin/busybox "$ir/bin/busybox"
  ln -s busybox "$ir/bin/sh"
  printf '%s\n' "$guest_init" >"$ir/init"
  chmod 755 "$ir/init"
  : >"$ir/modules.list"
  while read -r m; do
    [[ -n $m ]] || continue
    f=$(basename "$m")
    case $f in
      *.ko.xz) xz -dc "$moddir/$m" >"$ir/modules/${f%.xz}"; f=${f%.xz} ;;
      *.ko.zst) zstd -dcq "$moddir/$m" >"$ir/modules/${f%.zst}"; f=${f%.zst} ;;
      *) cp "$moddir/$m" "$ir/modules/$f" ;;
    esac
    echo "$f" >>"$ir/modules.list"
  done <<<"$want_list"
  (cd "$ir" && find . | busybox cpio -o -H newc 2>/dev/null) >"$initrd.tmp"
  mv "$initrd.tmp" "$initrd"
  rm -rf "$ir"
fi
flock -u 9
[[ -z $prepare ]] || exit 0

# --- run -----------------------------------------------------------------------------------------------------
# The command goes to the guest as a script on the host's disk, which the guest sees through the 9p share.
run=$(mktemp -d "$cache/run.XXXXXX")
log=$run/console.log
trap 'rm -rf "$run"' EXIT
{
  echo "export PATH=$(printf %q "$PATH") HOME=/root TERM=dumb"
  echo "cd $(printf %q "$repo") || exit 125"
  printf 'exec'
  printf ' %q' "$@"
  echo
} >"$run/cmd.sh"

set +e
timeout "$timeout_s" qemu-system-x86_64 \
  -accel tcg -m "$mem" -smp 1 -nodefaults -display none -no-reboot \
  -kernel "$kernel" -initrd "$initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 vmtest.script=$run/cmd.sh" \
  -serial stdio \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  </dev/null 2>"$run/qemu.err" | tee "$log" | awk '
    { sub(/\r$/, "") }
    !started { if ($0 ~ /@@vm-test-start@@/) started = 1; next }
    /@@vm-test-exit=[0-9]+@@/ { p = index($0, "@@vm-test-exit="); if (p > 1) print substr($0, 1, p - 1); done = 1 }
    !done { print; fflush() }
  '
qemu_status=${PIPESTATUS[0]}
set -e

if ! grep -q '@@vm-test-start@@' "$log"; then
  echo "vm-test: the guest never reached the command (qemu exit $qemu_status); console and qemu output:" >&2
  tail -n 40 "$log" >&2
  cat "$run/qemu.err" >&2
  exit 1
fi
code=$(sed -n 's/.*@@vm-test-exit=\([0-9]*\)@@.*/\1/p' "$log" | tail -1)
if [[ -z $code ]]; then
  if [[ $qemu_status == 124 ]]; then
    echo "vm-test: the command did not finish within ${timeout_s}s (VM_TEST_TIMEOUT)" >&2
  else
    echo "vm-test: the guest stopped before the command finished (qemu exit $qemu_status)" >&2
    cat "$run/qemu.err" >&2
  fi
  exit 1
fi
exit "$code"
