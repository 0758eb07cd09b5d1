#!/usr/bin/env bash
# Builds the wheels that a user installs without Rust, and the sdist, and checks each one.
#
#   scripts/build_wheels.sh [--out DIR] [--tools DIR] [--sdist] [--no-wheels] [x86_64] [aarch64]
#
# Wheels: abi3 (one wheel for CPython 3.10 and later), tagged manylinux_2_17 (manylinux2014),
# built by maturin with zig as the linker, so they link against glibc 2.17's symbol versions
# whatever glibc the build host has, and cross-compile to aarch64 from an x86_64 host. Each
# wheel is checked twice: `auditwheel show` must find it consistent with its tag, and
# scripts/check_wheel_glibc.py must find no glibc symbol newer than the tag claims. The AVX
# kernels stay chosen at run time: the build refuses a `-C target-cpu` or `-C target-feature`
# from RUSTFLAGS or a cargo config, which would make the wheel crash on older processors.
#
# --out DIR     where the wheels and the sdist go (default dist/)
# --tools DIR   make (or reuse) a venv at DIR with the pinned tools of scripts/wheel-tools.txt
#               (maturin, ziglang, auditwheel, from PyPI) and use it; without it, the tools are
#               taken from PATH (`maturin`, `auditwheel`, and `zig` or `python3 -m ziglang`)
# --sdist       also build the sdist and check its file list
# --no-wheels   build no wheel (with --sdist: the sdist alone)
# x86_64, aarch64   the processors to build for (default: both)
#
# STEWART_MANYLINUX (default 2_17) sets the glibc the tag claims, e.g. 2_28.
# Exit status: 0 when everything was built and passed its checks, 1 when a build or a check
# failed, 3 when a tool or a Rust target is missing (each one is named with how to get it).
set -euo pipefail
CALLER=$(pwd)
cd "$(dirname "$0")/.."
REPO=$(pwd)

OUT=dist
TOOLS=
SDIST=0
WHEELS=1
ARCHES=()
MANYLINUX=${STEWART_MANYLINUX:-2_17}
while [ $# -gt 0 ]; do
    case $1 in
        --out) OUT=${2:?--out needs a directory}; shift 2 ;;
        --tools) TOOLS=${2:?--tools needs a directory}; shift 2 ;;
        --sdist) SDIST=1; shift ;;
        --no-wheels) WHEELS=0; shift ;;
        x86_64 | aarch64) ARCHES+=("$1"); shift ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) echo "build_wheels.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
# Relative paths are the caller's.
case $OUT in /*) ;; *) OUT=$CALLER/$OUT ;; esac
case $TOOLS in /* | "") ;; *) TOOLS=$CALLER/$TOOLS ;; esac
[ ${#ARCHES[@]} -gt 0 ] || ARCHES=(x86_64 aarch64)
[ "$WHEELS" = 1 ] || ARCHES=()
if ! [[ $MANYLINUX =~ ^2_[0-9]+$ ]]; then
    echo "build_wheels.sh: STEWART_MANYLINUX='$MANYLINUX' is not of the form 2_17" >&2
    exit 2
fi
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

if [ -n "$TOOLS" ]; then
    # Reused while its stamp matches the pinned list.
    if ! cmp -s scripts/wheel-tools.txt "$TOOLS/wheel-tools.txt" 2>/dev/null; then
        echo "==> tools venv $TOOLS (scripts/wheel-tools.txt, from PyPI)"
        [ -x "$TOOLS/bin/python" ] || { mkdir -p "$(dirname "$TOOLS")" && python3 -m venv "$TOOLS"; }
        "$TOOLS/bin/python" -m pip install --quiet --disable-pip-version-check \
            -r scripts/wheel-tools.txt
        cp scripts/wheel-tools.txt "$TOOLS/wheel-tools.txt"
    fi
    export PATH="$TOOLS/bin:$PATH"
fi

# Everything that is missing is said at once, before anything is built.
missing=()
get_tools="pip install -r scripts/wheel-tools.txt into a venv whose bin/ is first on PATH, or pass --tools DIR"
command -v maturin >/dev/null 2>&1 || missing+=("maturin (the build backend): $get_tools")
if [ ${#ARCHES[@]} -gt 0 ]; then
    if ! command -v zig >/dev/null 2>&1 && ! python3 -m ziglang version >/dev/null 2>&1; then
        missing+=("zig (the linker that targets glibc ${MANYLINUX/_/.}): neither \`zig\` nor \`python3 -m ziglang\` on PATH; $get_tools (the ziglang package)")
    fi
    command -v auditwheel >/dev/null 2>&1 || missing+=("auditwheel (checks the manylinux tag): $get_tools")
    if command -v rustc >/dev/null 2>&1; then
        sysroot=$(rustc --print sysroot)
        for arch in "${ARCHES[@]}"; do
            triple=$arch-unknown-linux-gnu
            if [ ! -d "$sysroot/lib/rustlib/$triple/lib" ]; then
                missing+=("the Rust standard library for $triple (to cross-compile the $arch wheel): \`rustup target add $triple\`, or build on an $arch host, or leave $arch out of the arguments")
            fi
        done
    else
        missing+=("rustc and cargo (Rust $(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml) or later): https://rustup.rs or the distribution's rustc and cargo packages")
    fi
fi
if [ ${#missing[@]} -gt 0 ]; then
    echo "build_wheels.sh: cannot build; missing:" >&2
    printf '  - %s\n' "${missing[@]}" >&2
    exit 3
fi

# A distributed wheel must run on every processor of its architecture: no CPU-specific codegen.
flags=$(env | grep -E '^(RUSTFLAGS|CARGO_ENCODED_RUSTFLAGS|CARGO_BUILD_RUSTFLAGS|CARGO_TARGET_[A-Z0-9_]+_RUSTFLAGS)=' || true)
configs=()
dir=$REPO
while :; do
    for f in "$dir/.cargo/config" "$dir/.cargo/config.toml"; do [ -f "$f" ] && configs+=("$f"); done
    [ "$dir" = / ] && break
    dir=$(dirname "$dir")
done
for f in "${CARGO_HOME:-$HOME/.cargo}/config" "${CARGO_HOME:-$HOME/.cargo}/config.toml"; do
    [ -f "$f" ] && configs+=("$f")
done
bad=$(printf '%s\n' "$flags" | grep -E 'target-cpu|target-feature' || true)
for f in "${configs[@]}"; do
    if grep -qE 'target-cpu|target-feature' "$f"; then bad+=$'\n'"$f: $(grep -E 'target-cpu|target-feature' "$f")"; fi
done
if [ -n "${bad//[[:space:]]/}" ]; then
    echo "build_wheels.sh: refusing to build a distributed wheel with CPU-specific code generation" >&2
    echo "(the AVX kernels are chosen at run time; a wheel built this way crashes on older CPUs):" >&2
    printf '%s\n' "$bad" | sed '/^$/d; s/^/  /' >&2
    echo "unset the variable or remove the flag, then build again" >&2
    exit 1
fi

say() { printf '\n==> %s\n' "$*"; }
human() { awk -v b="$1" 'BEGIN { printf "%.2f MB", b / 1e6 }'; }
built=()

for arch in "${ARCHES[@]}"; do
    triple=$arch-unknown-linux-gnu
    tag=manylinux_${MANYLINUX}_$arch
    say "wheel for $arch: maturin build --release --strip --zig --target $triple --compatibility manylinux_$MANYLINUX"
    stage=$(mktemp -d "${TMPDIR:-/tmp}/stewart-wheel.XXXXXX")
    start=$SECONDS
    maturin build --release --strip --zig --target "$triple" --compatibility "manylinux_$MANYLINUX" \
        --out "$stage"
    wheel=$(ls "$stage"/stewart-*.whl)
    mv "$wheel" "$OUT/"
    rmdir "$stage"
    wheel=$OUT/$(basename "$wheel")
    echo "built $(basename "$wheel") ($(human "$(stat -c %s "$wheel")")) in $((SECONDS - start)) s"

    say "auditwheel show $(basename "$wheel")"
    report=$(auditwheel show "$wheel")
    echo "$report"
    found=$(echo "$report" | tr '\n' ' ' |
        sed -n 's/.*consistent with the following platform tag: *"\(manylinux_[0-9]*_[0-9]*_[a-z0-9_]*\)".*/\1/p')
    want=${MANYLINUX/_/.}
    have=$(echo "$found" | sed -n "s/^manylinux_\([0-9]*\)_\([0-9]*\)_$arch\$/\1.\2/p")
    if [ -z "$have" ] || [ "$(printf '%s\n%s\n' "$have" "$want" | sort -V | tail -1)" != "$want" ]; then
        echo "FAIL: auditwheel finds $(basename "$wheel") consistent with '${found:-no manylinux tag}', not $tag" >&2
        exit 1
    fi
    echo "auditwheel: consistent with $found (claimed: $tag)"
    python3 scripts/check_wheel_glibc.py "$wheel"
    built+=("$wheel")
done

if [ "$SDIST" = 1 ]; then
    say "sdist: maturin sdist"
    stage=$(mktemp -d "${TMPDIR:-/tmp}/stewart-sdist.XXXXXX")
    maturin sdist --out "$stage"
    sdist=$(ls "$stage"/stewart-*.tar.gz)
    mv "$sdist" "$OUT/"
    rmdir "$stage"
    sdist=$OUT/$(basename "$sdist")
    files=$(tar tzf "$sdist")
    top=$(basename "$sdist" .tar.gz)
    status=0
    for need in LICENSE-MIT LICENSE-APACHE README.md CHANGELOG.md Cargo.toml Cargo.lock \
        pyproject.toml crates/stewart-core/Cargo.toml crates/stewart-core/src/lib.rs \
        crates/stewart-py/Cargo.toml crates/stewart-py/src/lib.rs python/stewart/__init__.py \
        python/stewart/_core.pyi python/stewart/py.typed PKG-INFO; do
        grep -qx "$top/$need" <<<"$files" || { echo "FAIL: the sdist lacks $need" >&2; status=1; }
    done
    grep -q "^$top/python/stewart/scenarios/.*\.toml$" <<<"$files" ||
        { echo "FAIL: the sdist lacks the built-in scenarios" >&2; status=1; }
    # `report/` and `out/` are the command line's output at the top (the package has a
    # `stewart/report/` of its own); the rest is build output anywhere.
    extra=$(grep -E '^[^/]+/(report|out)(/|$)|(^|/)(target|\.venv|\.git|__pycache__|\.hypothesis|\.pytest_cache|\.ruff_cache|dist)(/|$)|\.(so|pyd|whl|npz|pyc)$|results\.json$|work_precision\.json$' <<<"$files" || true)
    if [ -n "$extra" ]; then
        echo "FAIL: the sdist carries files it does not need:" >&2
        echo "$extra" | head -20 | sed 's/^/  /' >&2
        status=1
    fi
    [ "$status" = 0 ] || exit 1
    echo "sdist $(basename "$sdist"): $(wc -l <<<"$files") files, $(human "$(stat -c %s "$sdist")"); licenses, README, CHANGELOG, Cargo.lock present; no build output"
    built+=("$sdist")
fi

say "built in $OUT"
for f in "${built[@]}"; do echo "  $(basename "$f")  $(human "$(stat -c %s "$f")")"; done
