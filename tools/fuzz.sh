#!/usr/bin/env bash
# Fuzz the config parser and validator (issue 8) with libFuzzer for a bounded time.
#   tools/fuzz.sh [SECONDS]     run for SECONDS (default 60) of fuzzing, then stop
# Builds tests/fuzz/fuzz_config with clang in a separate directory (BUILD_DIR, default build-fuzz;
# -DQUADSIM_FUZZ=ON, ASan + UBSan), seeds the corpus from configs/ (shipped configs with their
# vehicle files inlined, so the seeds pass validation) and tests/fuzz/regressions/, and runs with the
# dictionary tools/fuzz_dict.py writes to BUILD_DIR/fuzz-config.dict (tests/fuzz/config.dict's hand-written
# tokens plus every key and choice of configs/schema/quadsim.config.schema.json).
# A finding is written to BUILD_DIR/artifacts/; copy it into tests/fuzz/regressions/ once fixed
# (tests/io/test_fuzz_regressions.cpp replays every file there).
# Environment: BUILD_DIR, JOBS (build parallelism, default 1), QUADSIM_SKIP_APT=1 to skip installs,
#   FUZZ_ARGS (extra libFuzzer flags, e.g. "-max_len=16384").
set -euo pipefail

seconds="${1:-60}"
case "$seconds" in '' | *[!0-9]*) echo "usage: tools/fuzz.sh [SECONDS]" >&2; exit 2 ;; esac
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build-fuzz}"
jobs="${JOBS:-1}"

apt_install() {
  [ "${QUADSIM_SKIP_APT:-0}" = "1" ] && { echo "fuzz: missing $*, and QUADSIM_SKIP_APT=1" >&2; exit 1; }
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "fuzz: need root (or sudo) to install $*" >&2; exit 1; }
    sudo="sudo"
  fi
  echo "fuzz: installing $*" >&2
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q "$@"
}

# clang, and the libFuzzer runtime (Debian ships it in libclang-rt-<version>-dev).
command -v clang++ >/dev/null && command -v clang >/dev/null || apt_install clang
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' > "$probe/p.cpp"
if ! clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" 2>/dev/null; then
  ver="$(clang++ --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -1)"
  apt_install "libclang-rt-${ver:-14}-dev"
fi

# The dictionary: keys and choices come from the schema, so a new controller's keys need no edit here.
# Written before the (long) build, so a bad hand-written token fails at once.
command -v python3 >/dev/null || { echo "fuzz: python3 is needed to write the dictionary (tools/fuzz_dict.py)" >&2; exit 1; }
dict="$build_dir/fuzz-config.dict"
python3 tools/fuzz_dict.py --output "$dict"

# SUNDIALS: tools/setup.sh's optimised source build when it is there, else Debian's libsundials-dev
# (which tools/setup.sh installs only when the source build fails).
sundials=()
if [ -f build/_deps/sundials-install/lib/cmake/sundials/SUNDIALSConfig.cmake ]; then
  sundials=(-DSUNDIALS_DIR="$here/build/_deps/sundials-install/lib/cmake/sundials")
else
  dpkg-query -W -f='${Status}' libsundials-dev 2>/dev/null | grep -q "install ok installed" ||
    apt_install libsundials-dev
fi
CC=clang CXX=clang++ cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADSIM_FUZZ=ON \
  -DQUADSIM_BUILD_TESTS=OFF -DQUADSIM_BUILD_BENCH=OFF "${sundials[@]}" >/dev/null
cmake --build "$build_dir" -j "$jobs" --target fuzz_config
fuzzer="$build_dir/tests/fuzz/fuzz_config"

# Seeds: each shipped config with "vehicle": "FILE" replaced by the file's content, the vehicle files
# themselves, and the regression inputs. The corpus directory (first argument) keeps what the fuzzer
# finds between runs.
seeds="$build_dir/fuzz-seeds"
corpus="$build_dir/fuzz-corpus"
artifacts="$build_dir/artifacts"
mkdir -p "$seeds" "$corpus" "$artifacts"
for f in configs/*.json configs/vehicles/*.json; do
  out="$seeds/$(echo "$f" | tr '/' '_')"
  if command -v python3 >/dev/null; then
    python3 - "$f" "$out" <<'EOF'
import json, os, sys
src, dst = sys.argv[1], sys.argv[2]
doc = json.load(open(src))
if isinstance(doc, dict) and isinstance(doc.get("vehicle"), str):
    doc["vehicle"] = json.load(open(os.path.join(os.path.dirname(src), doc["vehicle"])))
json.dump(doc, open(dst, "w"), indent=1)
EOF
  else
    cp "$f" "$out"
  fi
done

echo "fuzz: running $fuzzer for ${seconds}s (artifacts in $artifacts/)" >&2
set +e
# shellcheck disable=SC2086
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
  -dict="$dict" -artifact_prefix="$artifacts/" -print_final_stats=1 ${FUZZ_ARGS:-} \
  "$corpus" "$seeds" tests/fuzz/regressions
rc=$?
set -e
if [ $rc -ne 0 ]; then
  echo "fuzz: FOUND A PROBLEM (exit $rc); inputs in $artifacts/:" >&2
  ls -l "$artifacts" >&2
  exit $rc
fi
echo "fuzz: no findings in ${seconds}s" >&2
