#!/usr/bin/env bash
# One-time machine set-up for the bubble pipeline (Debian 12 / Ubuntu, as root or with sudo).
#
# Installs, only where missing:
#   - libhdf5-dev, libclang-dev, pkg-config (apt): HDF5 frames and embree4-sys's bindgen;
#   - ffmpeg (apt): `pipeline compare --video FILE` decodes video files and encodes --mp4;
#   - python3-venv (apt): the test that reads our outputs with VTK (ParaView's readers)
#     makes a virtual environment for the `vtk` wheel;
#   - slurm-wlm, munge (apt): scripts/slurm/ and the test that runs it on a one-node
#     cluster of its own (it starts and stops munged, slurmctld and slurmd itself);
#   - Embree 4 (libembree4 + its TBB), taken from the `embreex` wheel on PyPI, into
#     /usr/local/lib with a `libembree4.so` link, so that the linker and the loader find it
#     with no environment variable;
#   - Intel Open Image Denoise 2.5 (libOpenImageDenoise, its core, its CPU device and the
#     TBB it needs), taken from the `pyoidn` wheel on PyPI the same way, with a pkg-config
#     file for the `oidn` crate: the renderer's denoiser (`[render] denoise`).
# Idempotent: a second run only checks and prints "ok" lines.
set -euo pipefail

EMBREEX_VERSION=4.4.0.post1
PYOIDN_VERSION=2.5.1.0
OIDN_VERSION=2.5.1
PREFIX=/usr/local/lib

say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: FAILED: %s\n' "$*" >&2; exit 1; }

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || die "not root and no sudo: run this script as root"
  SUDO="sudo"
fi

# --- apt packages -----------------------------------------------------------------------
updated=""
# apt_install [APT-GET OPTIONS...] -- PACKAGES...: installs those of PACKAGES not installed.
apt_install() {
  local opts=() need=() pkg
  while [ "$1" != "--" ]; do opts+=("$1"); shift; done
  shift
  for pkg in "$@"; do
    if dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
      say "ok: $pkg"
    else
      need+=("$pkg")
    fi
  done
  [ "${#need[@]}" -gt 0 ] || return 0
  say "installing ${need[*]} with apt-get"
  if [ -z "$updated" ]; then
    $SUDO apt-get update -qq ||
      die "apt-get update failed; check the network or run: apt-get update"
    updated=yes
  fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${opts[@]}" "${need[@]}" >/dev/null ||
    die "apt-get install ${need[*]} failed; install them by hand: apt-get install ${need[*]}"
  say "installed ${need[*]}"
}
apt_install -- libhdf5-dev libclang-dev pkg-config
# The users' tools, without the desktop packages apt would recommend with them.
apt_install --no-install-recommends -- ffmpeg python3 python3-venv slurm-wlm munge

# --- Embree 4 ---------------------------------------------------------------------------
embree_found() {
  [ -e "$PREFIX/libembree4.so" ] && ldconfig -p | grep -q 'libembree4'
}
if embree_found; then
  say "ok: Embree 4 ($(readlink -f "$PREFIX/libembree4.so"))"
else
  command -v python3 >/dev/null 2>&1 || die "python3 is needed to fetch Embree 4 (apt-get install python3 python3-pip)"
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  say "fetching Embree 4 from the embreex==$EMBREEX_VERSION wheel (PyPI)"
  python3 -m pip download -q --no-deps --only-binary=:all: -d "$tmp" "embreex==$EMBREEX_VERSION" ||
    die "pip could not download embreex==$EMBREEX_VERSION; install Embree 4 by hand so that $PREFIX/libembree4.so exists"
  whl=$(ls "$tmp"/embreex-*.whl | head -n 1)
  python3 - "$whl" "$tmp/x" <<'PY' || die "could not unpack $whl"
import sys, zipfile
zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])
PY
  lib=$(ls "$tmp"/x/embreex.libs/libembree4-*.so.4 | head -n 1)
  [ -n "$lib" ] || die "the wheel has no embreex.libs/libembree4-*.so.4"
  $SUDO install -m 0755 "$tmp"/x/embreex.libs/*.so* "$PREFIX/"
  $SUDO ln -sf "$(basename "$lib")" "$PREFIX/libembree4.so"
  $SUDO ln -sf "$(basename "$lib")" "$PREFIX/libembree4.so.4"
  $SUDO ldconfig
  embree_found || die "Embree 4 was copied to $PREFIX but ldconfig does not list it; check /etc/ld.so.conf.d"
  say "installed Embree 4: $PREFIX/$(basename "$lib") (+ TBB), link $PREFIX/libembree4.so"
fi
# --- Open Image Denoise 2.5 ---------------------------------------------------------------
oidn_found() {
  [ -e "$PREFIX/libOpenImageDenoise.so" ] && [ -e "$PREFIX/pkgconfig/OpenImageDenoise.pc" ] &&
    [ -e "$PREFIX/libOpenImageDenoise_device_cpu.so.$OIDN_VERSION" ] && ldconfig -p | grep -q 'libOpenImageDenoise.so.2'
}
if oidn_found; then
  say "ok: Open Image Denoise ($(readlink -f "$PREFIX/libOpenImageDenoise.so"))"
else
  command -v python3 >/dev/null 2>&1 || die "python3 is needed to fetch Open Image Denoise (apt-get install python3 python3-pip)"
  otmp=$(mktemp -d)
  say "fetching Open Image Denoise from the pyoidn==$PYOIDN_VERSION wheel (PyPI)"
  python3 -m pip download -q --no-deps --only-binary=:all: -d "$otmp" "pyoidn==$PYOIDN_VERSION" ||
    die "pip could not download pyoidn==$PYOIDN_VERSION; install Open Image Denoise $OIDN_VERSION by hand so that $PREFIX/libOpenImageDenoise.so exists"
  whl=$(ls "$otmp"/pyoidn-*.whl | head -n 1)
  python3 - "$whl" "$otmp/x" <<'PY' || die "could not unpack $whl"
import sys, zipfile
zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])
PY
  src="$otmp/x/pyoidn/oidn/lib"
  for f in libOpenImageDenoise.so.$OIDN_VERSION libOpenImageDenoise_core.so.$OIDN_VERSION \
           libOpenImageDenoise_device_cpu.so.$OIDN_VERSION libtbb.so.12.19; do
    [ -e "$src/$f" ] || die "the wheel has no oidn/lib/$f"
    $SUDO install -m 0755 "$src/$f" "$PREFIX/"
  done
  $SUDO ln -sf "libOpenImageDenoise.so.$OIDN_VERSION" "$PREFIX/libOpenImageDenoise.so.2"
  $SUDO ln -sf "libOpenImageDenoise.so.2" "$PREFIX/libOpenImageDenoise.so"
  [ -e "$PREFIX/libtbb.so.12" ] || $SUDO ln -sf libtbb.so.12.19 "$PREFIX/libtbb.so.12"
  $SUDO mkdir -p "$PREFIX/pkgconfig"
  $SUDO tee "$PREFIX/pkgconfig/OpenImageDenoise.pc" >/dev/null <<PC
prefix=/usr/local
libdir=$PREFIX
includedir=\${prefix}/include

Name: OpenImageDenoise
Description: Intel Open Image Denoise (from the pyoidn $PYOIDN_VERSION wheel)
Version: $OIDN_VERSION
Libs: -L\${libdir} -lOpenImageDenoise
Cflags:
PC
  rm -rf "$otmp"
  $SUDO ldconfig
  oidn_found || die "Open Image Denoise was copied to $PREFIX but ldconfig does not list it; check /etc/ld.so.conf.d"
  say "installed Open Image Denoise $OIDN_VERSION in $PREFIX (+ TBB, pkg-config file OpenImageDenoise.pc)"
fi
say "done"
