#!/usr/bin/env bash
# Builds SUNDIALS with optimisation from Debian's own source package, into a prefix in the build tree.
#
# Why: Debian bookworm's libsundials 6.4.1 binaries are compiled without optimisation (debian/rules
# passes -DCMAKE_C_FLAGS=-fcommon, which replaces dpkg-buildflags' "-g -O2"; the disassembly shows -O0
# code), and CVODE's cost on our 13-element state is almost all its own per-step bookkeeping. Same
# version and source as the binary package, so the same algorithm; only the compiler flags differ.
#
# Only what quadsim links is built: CVODE, the serial N_Vector, the dense SUNMatrix/SUNLinearSolver
# and the fixed-point/Newton SUNNonlinearSolvers (SUNDIALS always builds its small core modules too).
#
#   tools/build_sundials.sh [PREFIX]        default PREFIX: build/_deps/sundials-install
#   On success it prints the directory to pass as -DSUNDIALS_DIR (PREFIX/lib/cmake/sundials) on
#   stdout, and nothing else (all messages go to stderr):
#   cmake -S . -B build -DSUNDIALS_DIR="$(tools/build_sundials.sh)"
#
# Needs (tools/setup.sh installs them in every mode): a C compiler (gcc), make, cmake, tar with xz
# (xz-utils), and apt for `apt-get source --download-only`, which only downloads (no dpkg-dev: nothing
# is unpacked with dpkg-source). Not Debian's libsundials-dev: quadsim then uses this install's headers,
# libraries and CMake package alone.
# Environment: SUNDIALS_CFLAGS (default "-O3 -fno-semantic-interposition": 2.5 % faster than -O2, same results;
# the flag lets calls inside the library skip the PLT), JOBS (default nproc), QUADSIM_SKIP_APT=1 to never
# touch apt (the source must then already be in build/_deps/sundials-src).
# Exits non-zero on any failure; the caller falls back to the binary package.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${1:-$here/build/_deps/sundials-install}"
mkdir -p "$prefix"
prefix="$(cd "$prefix" && pwd)"
deps="$(dirname "$prefix")"
src_dl="$deps/sundials-src"
src_dir="$deps/sundials-6.4.1"
bld="$deps/sundials-build"
cflags="${SUNDIALS_CFLAGS:--O3 -fno-semantic-interposition}"
jobs="${JOBS:-$(nproc 2>/dev/null || echo 2)}"
version="6.4.1"

log() { echo "build_sundials: $*" >&2; }

# Done already (same flags)? The stamp makes re-running the set-up cheap.
stamp="$prefix/.quadsim-sundials-stamp"
want="sundials $version cflags=$cflags"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -f "$prefix/lib/cmake/sundials/SUNDIALSConfig.cmake" ]; then
  log "already built in $prefix ($want)"
  echo "$prefix/lib/cmake/sundials"
  exit 0
fi

sudo_cmd() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    log "need root (or sudo) for: $*"; return 1; fi
}

# 0. The tools the build needs, named when missing (before anything is downloaded).
for tool in cc make cmake tar xz; do
  command -v "$tool" >/dev/null || { log "$tool is missing (tools/setup.sh installs gcc make cmake xz-utils)"; exit 1; }
done

# 1. The source package: apt-get source needs a deb-src entry for the suite of the binary packages.
mkdir -p "$src_dl"
orig="$(ls "$src_dl"/sundials_${version}*.orig.tar.* 2>/dev/null | head -1 || true)"
if [ -z "$orig" ]; then
  [ "${QUADSIM_SKIP_APT:-0}" = "1" ] && { log "no source in $src_dl and QUADSIM_SKIP_APT=1"; exit 1; }
  codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
  [ -n "$codename" ] || { log "cannot tell the Debian suite from /etc/os-release"; exit 1; }
  if ! grep -rqsE "^(deb-src|Types:.*deb-src)" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    list=/etc/apt/sources.list.d/quadsim-deb-src.sources
    log "adding a deb-src entry for $codename in $list"
    sudo_cmd tee "$list" >/dev/null <<EOF
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: $codename $codename-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    sudo_cmd apt-get update -q >/dev/null
  fi
  # The source of exactly the installed binary package when there is one (libsundials-dev is not needed
  # and not installed by tools/setup.sh, so usually the suite's newest source of 6.4.1).
  binver="$(dpkg-query -W -f='${Version}' libsundials-dev 2>/dev/null || true)"
  fetch() { (cd "$src_dl" && apt-get source --download-only "sundials${binver:+=$binver}" >/dev/null 2>&1); }
  fetch || { sudo_cmd apt-get update -q >/dev/null && fetch; } || {
    log "apt-get source sundials${binver:+=$binver} failed (stale package lists? apt-get update)"; exit 1; }
  orig="$(ls "$src_dl"/sundials_${version}*.orig.tar.* | head -1)"
fi

# 2. Unpack the upstream tarball. Debian's patches are not applied: they change install paths,
#    test lists and installed headers only, nothing that is compiled into the libraries we use.
rm -rf "$src_dir" "$bld"
mkdir -p "$src_dir"
tar -xf "$orig" -C "$src_dir" --strip-components=1

# 3. Configure and build: shared libraries (the SUNDIALS::*_shared targets quadsim links), 64-bit
#    indices and double precision as in Debian's build, everything else off.
start=$(date +%s)
cmake -S "$src_dir" -B "$bld" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_FLAGS_RELEASE="$cflags -DNDEBUG" -DCMAKE_C_FLAGS="-fcommon" \
  -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_INSTALL_LIBDIR=lib \
  -DBUILD_SHARED_LIBS=ON -DBUILD_STATIC_LIBS=OFF \
  -DSUNDIALS_PRECISION=DOUBLE -DSUNDIALS_INDEX_SIZE=64 \
  -DBUILD_CVODE=ON -DBUILD_ARKODE=OFF -DBUILD_CVODES=OFF -DBUILD_IDA=OFF -DBUILD_IDAS=OFF -DBUILD_KINSOL=OFF \
  -DBUILD_NVECTOR_MANYVECTOR=OFF -DENABLE_MPI=OFF -DENABLE_OPENMP=OFF -DENABLE_PTHREAD=OFF \
  -DENABLE_LAPACK=OFF -DENABLE_KLU=OFF -DENABLE_PETSC=OFF -DENABLE_HYPRE=OFF \
  -DBUILD_FORTRAN_MODULE_INTERFACE=OFF -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF -DEXAMPLES_INSTALL=OFF \
  -DBUILD_TESTING=OFF >"$deps/sundials-configure.log" 2>&1 || { log "configure failed, see $deps/sundials-configure.log"; exit 1; }
cmake --build "$bld" -j "$jobs" >"$deps/sundials-build.log" 2>&1 || { log "build failed, see $deps/sundials-build.log"; exit 1; }
cmake --install "$bld" >/dev/null 2>&1
[ -f "$prefix/lib/cmake/sundials/SUNDIALSConfig.cmake" ] || { log "install has no SUNDIALSConfig.cmake"; exit 1; }
echo "$want" >"$stamp"
log "built $want into $prefix in $(( $(date +%s) - start )) s"
echo "$prefix/lib/cmake/sundials"
