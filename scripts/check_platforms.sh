#!/usr/bin/env bash
# Builds the core's C kernels (core/_kernels.c) on other Linux platforms and runs the core tests there.
#
# Usage: scripts/check_platforms.sh [--roots-only] [SUITE/ARCH...]
#        (default: trixie/amd64 trixie/arm64 bookworm/arm64; --roots-only makes the cached roots and stops)
#
# For each platform, a Debian root file system made by debootstrap (Debian 13 "trixie" has Python 3.13, Debian 12
# "bookworm" Python 3.11); a foreign architecture runs under qemu's user-mode emulation, through binfmt_misc:
#   1. makes the root (minbase, plus gcc, python3-dev and python3-venv), cached between runs, see
#      PLATFORM_CACHE_DIR;
#   2. copies the project in (the working tree's tracked files, edits included), makes a venv and pip-installs the
#      project, which builds core/_kernels.c with the root's own gcc, plus what tests/core imports (pytest,
#      hypothesis, scipy and pytransform3d, pinned as the `test` extra pins them), from PyPI;
#   3. fails unless the installed core runs its C kernels (`core.KERNELS == "c"`): the build is optional, so a
#      failed compile would otherwise fall back to numpy quietly;
#   4. runs PLATFORM_TESTS from a folder without the sources, so that the installed wheel is what is tested;
#   5. prints one line per platform (architecture, Python, gcc, kernels, tests passed and failed, seconds) and
#      exits non-zero if any platform failed.
# It is too long for CI: about 30 minutes on two cores with the roots cached, most of it the emulated test runs,
# and 7 to 10 minutes more for each arm64 root made. It runs one platform at a time, niced (one run per cache
# folder, by a lock), and each root's mounts live in a private mount namespace, gone when it ends.
#
# Needs root (for debootstrap, chroot and mount), debootstrap (scripts/install_system_deps.sh installs it), for
# a foreign architecture qemu-user-static registered with binfmt_misc's fix-binary flag (installed through
# scripts/install_system_deps.sh when missing), and PyPI and a Debian mirror.
#
# Environment:
#   PLATFORM_CACHE_DIR  where the root file systems are kept (default ${TMPDIR:-/tmp}/rotation-service-platforms)
#   PLATFORM_MIRROR     the Debian mirror (default: the host's, from its apt sources)
#   PLATFORM_TESTS      the pytest arguments (default: tests/core)
#   PLATFORM_TIMEOUT    seconds one platform's test run may take (default 10800)
#   PLATFORM_QEMU_CPU   the CPU that qemu emulates for a foreign architecture (default for arm64: neoverse-n1,
#                       as in Graviton 2 and Ampere Altra). Not qemu's own default, "max": it offers SME, and
#                       under Debian 12's qemu 7.2 OpenBLAS then picks its armv9sme kernels, with which numpy's
#                       matmul (the references use it) gives wrong products, off by whole units
set -euo pipefail

if ((EUID != 0)); then
    if command -v sudo >/dev/null 2>&1; then
        exec sudo \
            --preserve-env=TMPDIR,PLATFORM_CACHE_DIR,PLATFORM_MIRROR,PLATFORM_TESTS,PLATFORM_TIMEOUT,PLATFORM_QEMU_CPU \
            bash "$0" "$@"
    fi
    echo "Expected to run as root (or with sudo), got uid $EUID" >&2
    exit 1
fi

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ROOTS_ONLY=0
if [[ ${1-} == --roots-only ]]; then
    ROOTS_ONLY=1
    shift
fi
PLATFORMS=("$@")
((${#PLATFORMS[@]})) || PLATFORMS=(trixie/amd64 trixie/arm64 bookworm/arm64)
PLATFORM_CACHE_DIR=${PLATFORM_CACHE_DIR:-${TMPDIR:-/tmp}/rotation-service-platforms}
PLATFORM_TESTS=${PLATFORM_TESTS:-tests/core}
PLATFORM_TIMEOUT=${PLATFORM_TIMEOUT:-10800}
PLATFORM_QEMU_CPU=${PLATFORM_QEMU_CPU-}
ROOT_PACKAGES=(python3 python3-dev python3-venv gcc libc6-dev)
ROOT_RECIPE_VERSION=1 # bump to invalidate cached roots
#: What tests/core imports besides the project's own dependencies, as the `test` extra pins it.
TEST_PACKAGES=(pytest hypothesis scipy pytransform3d)
HOST_SOURCES=/etc/apt/sources.list.d/debian.sources
HOST_CA_BUNDLE=/etc/ssl/certs/ca-certificates.crt
WORK=/opt/rotation-check # inside each root

# shellcheck source=scripts/common.sh
. "$ROOT/scripts/common.sh" # log, fail, now, seconds_since, deb822_mirror

for tool in debootstrap unshare chroot flock git tar python3 awk sha256sum nice timeout; do
    command -v "$tool" >/dev/null 2>&1 || fail "Expected '$tool' on PATH"
done
[[ $PLATFORM_TIMEOUT =~ ^[1-9][0-9]*$ ]] || fail "Expected PLATFORM_TIMEOUT in whole seconds, got '$PLATFORM_TIMEOUT'"

qemu_name() { # the binfmt_misc entry that runs a Debian architecture's binaries
    case $1 in
    amd64) echo x86_64 ;;
    arm64) echo aarch64 ;;
    armhf) echo arm ;;
    ppc64el) echo ppc64le ;;
    *) echo "$1" ;;
    esac
}

HOST_ARCH=$(dpkg --print-architecture)
needs_emulation() { [[ $1 != "$HOST_ARCH" ]]; }
qemu_cpu() { # the CPU model to emulate for a Debian architecture; empty: qemu's default
    if [[ -n $PLATFORM_QEMU_CPU ]]; then
        echo "$PLATFORM_QEMU_CPU"
    elif [[ $1 == arm64 ]]; then
        echo neoverse-n1
    fi
}
emulation_ready() { # a registered, enabled entry with the fix-binary flag, so chroot needs no qemu inside the root
    local entry
    entry=/proc/sys/fs/binfmt_misc/qemu-$(qemu_name "$1")
    [[ -r $entry ]] && grep -qx enabled "$entry" && grep -q '^flags: .*F' "$entry"
}

for platform in "${PLATFORMS[@]}"; do
    [[ $platform =~ ^[a-z]+/[a-z0-9]+$ ]] || fail "Expected SUITE/ARCH (like trixie/arm64), got '$platform'"
    arch=${platform#*/}
    if needs_emulation "$arch" && ! emulation_ready "$arch"; then
        [[ -d /proc/sys/fs/binfmt_misc ]] || fail "Expected binfmt_misc at /proc/sys/fs/binfmt_misc for $arch"
        [[ -e /proc/sys/fs/binfmt_misc/register ]] ||
            mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc
        bash "$ROOT/scripts/install_system_deps.sh" qemu-user-static binfmt-support
        if command -v update-binfmts >/dev/null 2>&1; then
            update-binfmts --enable "qemu-$(qemu_name "$arch")" || true
        fi
        emulation_ready "$arch" ||
            fail "Expected binfmt_misc to run $arch binaries through qemu (fix-binary flag); see update-binfmts"
    fi
done

# ---------------------------------------------------------------- clean-up --
mkdir -p "$PLATFORM_CACHE_DIR"
# One run at a time per cache: two would share each root's work folder, and each clears it before it starts.
exec {LOCK_FD}>"$PLATFORM_CACHE_DIR/.lock"
flock --nonblock "$LOCK_FD" ||
    fail "Expected no other run on $PLATFORM_CACHE_DIR, but one holds its lock: wait for it, or set PLATFORM_CACHE_DIR"
SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/rotation-platforms.XXXXXX")
PARTIAL=""

remove_tree() { # remove_tree DIR: never across a mount point, and never while anything is mounted beneath it
    local dir=$1
    [[ -e $dir ]] || return 0
    if awk -v prefix="$(realpath "$dir")/" 'index($5 "/", prefix) == 1 { found = 1 } END { exit !found }' \
        /proc/self/mountinfo; then
        echo "Something is still mounted under $dir: not removing it" >&2
        return 1
    fi
    rm -rf --one-file-system "$dir"
}

cleanup() {
    local rc=$?
    set +e
    trap - EXIT INT TERM
    [[ -n $PARTIAL ]] && remove_tree "$PARTIAL"
    rm -rf "$SCRATCH"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Niced, in a private mount namespace: whatever debootstrap or in_root mounts there goes away with it, even on a kill.
private_mounts() { nice -n 10 unshare --mount --propagation private -- "$@"; }

in_root() { # in_root ROOTFS [NAME=VALUE...] COMMAND...: COMMAND in ROOTFS with /proc, /sys and /dev, a clean
    # environment (plus the NAME=VALUE pairs) and nice
    local rootfs=$1
    shift
    # shellcheck disable=SC2016 # the inner shell expands its own arguments
    nice -n 10 unshare --mount --propagation private -- /bin/sh -c '
        rootfs=$1
        shift
        mount -t proc proc "$rootfs/proc" &&
            mount -t sysfs -o ro sysfs "$rootfs/sys" &&
            mount --rbind /dev "$rootfs/dev" &&
            exec chroot "$rootfs" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LC_ALL=C.UTF-8 \
                DEBIAN_FRONTEND=noninteractive PIP_CERT=/etc/ssl/certs/ca-certificates.crt \
                PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_DEFAULT_TIMEOUT=180 PYTHONDONTWRITEBYTECODE=1 "$@"
    ' sh "$rootfs" "$@"
}

# ----------------------------------------------------------------- 1. root --
debian_mirror() {
    # The first URI of the host's deb822 stanza that serves its own release: the same archive serves the others.
    local codename
    # shellcheck disable=SC1091 # the host's
    codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
    if [[ -n $codename ]]; then deb822_mirror "$HOST_SOURCES" "$codename"; fi
}
MIRROR=${PLATFORM_MIRROR:-$(debian_mirror)}
[[ -n $MIRROR ]] || fail "Expected PLATFORM_MIRROR, or a URIs: line for this host's release in $HOST_SOURCES"

build_root() { # build_root SUITE ARCH OUTPUT_DIR
    local suite=$1 arch=$2 output=$3 log_file="$SCRATCH/debootstrap-$1-$2.log"
    PARTIAL="$output.partial.$$"
    remove_tree "$PARTIAL"
    private_mounts debootstrap --variant=minbase --arch="$arch" "$suite" "$PARTIAL" "$MIRROR" \
        >"$log_file" 2>&1 || {
        tail -n 30 "$log_file" >&2
        fail "Expected debootstrap of $suite/$arch to succeed"
    }
    # The host's apt settings, so that apt works inside as outside, and its resolver.
    cp -a /etc/apt/apt.conf.d/. "$PARTIAL/etc/apt/apt.conf.d/"
    cp -L /etc/resolv.conf "$PARTIAL/etc/resolv.conf"
    {
        in_root "$PARTIAL" apt-get update &&
            in_root "$PARTIAL" apt-get install -y --no-install-recommends "${ROOT_PACKAGES[@]}" &&
            in_root "$PARTIAL" apt-get clean
    } >>"$log_file" 2>&1 || {
        tail -n 30 "$log_file" >&2
        fail "Expected ${ROOT_PACKAGES[*]} to install in the $suite/$arch root"
    }
    rm -rf "$PARTIAL"/var/lib/apt/lists/* "$PARTIAL"/usr/share/doc/* "$PARTIAL"/usr/share/man/*
    mv "$PARTIAL" "$output"
    PARTIAL=""
}

ROOTFS=""
root_for() { # root_for SUITE ARCH: sets ROOTFS to the cached root's path, made first if missing
    local suite=$1 arch=$2 key dir
    key=$(printf '%s\n' "$ROOT_RECIPE_VERSION" "$suite" "$arch" "$MIRROR" "${ROOT_PACKAGES[*]}" |
        sha256sum | cut -c1-16)
    dir="$PLATFORM_CACHE_DIR/debian-$suite-$arch-$key"
    if [[ ! -d $dir ]]; then
        # drop roots of older recipes for this platform
        find "$PLATFORM_CACHE_DIR" -mindepth 1 -maxdepth 1 -name "debian-$suite-$arch-*" -print0 |
            while IFS= read -r -d '' old; do remove_tree "$old"; done
        build_root "$suite" "$arch" "$dir"
    fi
    ROOTFS=$dir
}

if ((ROOTS_ONLY)); then
    for platform in "${PLATFORMS[@]}"; do
        log "$platform: root"
        root_for "${platform%/*}" "${platform#*/}"
        echo "root: $ROOTFS"
    done
    exit 0
fi

# ------------------------------------------------------ 2. source, build --
# The working tree's tracked files with their edits (a stash commit, which changes nothing), else HEAD.
SOURCE_COMMIT=$(git -C "$ROOT" stash create 2>/dev/null || true)
SOURCE_COMMIT=${SOURCE_COMMIT:-HEAD}
SOURCE_LABEL=$(git -C "$ROOT" describe --always --dirty)
git -C "$ROOT" archive --format=tar -o "$SCRATCH/source.tar" "$SOURCE_COMMIT"

python3 - "$ROOT/pyproject.toml" "${TEST_PACKAGES[@]}" >"$SCRATCH/test-requirements.txt" <<'PY'
import re
import sys
import tomllib

with open(sys.argv[1], "rb") as handle:
    extra = tomllib.load(handle)["project"]["optional-dependencies"]["test"]
wanted = set(sys.argv[2:])
picked = [item for item in extra if re.match(r"[A-Za-z0-9._-]+", item).group(0).lower() in wanted]
missing = wanted - {re.match(r"[A-Za-z0-9._-]+", item).group(0).lower() for item in picked}
if missing:
    sys.exit(f"Expected {sorted(missing)} in the test extra of pyproject.toml")
print("\n".join(picked))
PY

# The check inside a root: venv, install (the build), the backend gate, the tests.
# Arguments: the work folder, the test run's time limit in seconds, then pytest's.
cat >"$SCRATCH/check.sh" <<'SH'
set -eu
work=$1
limit=$2
shift 2
cd "$work"
python3 -m venv venv
start=$(date +%s)
if ! venv/bin/pip install -v --no-compile --progress-bar off ./src -r test-requirements.txt >install.log 2>&1; then
    tail -n 40 install.log >&2
    echo "STAGE install failed" >&2
    exit 2
fi
echo "install_seconds $(($(date +%s) - start))"
# the compiler's command line for the kernels, for the log
grep -m 1 -o "[^ ]*gcc .*core/_kernels\.c.*" install.log | sed 's/^/compile /' || true
echo "compile_warnings $(grep -c "core/_kernels\.c:[0-9]*:[0-9]*: warning" install.log || true)"
echo "gcc $(gcc -dumpfullversion)"
cd run
if ! ../venv/bin/python - <<'PY'; then
import platform
import sys
from pathlib import Path

import numpy
import scipy

import core

print("machine", platform.machine())
print("python", platform.python_version())
print("numpy", numpy.__version__)
print("scipy", scipy.__version__)
print("kernels", core.KERNELS, core.KERNEL_THREADS)
print("core_from", "site-packages" if "site-packages" in Path(core.__file__).parts else core.__file__)
sys.exit(0 if core.KERNELS == "c" else 4)
PY
    # the build is optional: show why it did not happen
    grep -E "core/_kernels\.c:[0-9]+:[0-9]+: error|building extension .* failed" ../install.log | head -n 20 >&2
    echo "STAGE expected core.KERNELS == c" >&2
    exit 4
fi
start=$(date +%s)
set +e
timeout --kill-after=30 "$limit" ../venv/bin/python -m pytest "$@" -q -p no:cacheprovider \
    --junitxml="$work/junit.xml" >"$work/tests.log" 2>&1
status=$?
set -e
echo "test_seconds $(($(date +%s) - start))"
echo "pytest_status $status"
SH

# -------------------------------------------------------------- 3. check ---
read -r -a TEST_ARGS <<<"$PLATFORM_TESTS"
RESULTS=()
FAILED=0

junit_counts() { # junit_counts FILE: "passed failed skipped" (errors count as failed)
    python3 - "$1" <<'PY'
import sys
import xml.etree.ElementTree as ET

root = ET.parse(sys.argv[1]).getroot()
suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
total = sum(int(s.get("tests", 0)) for s in suites)
failed = sum(int(s.get("failures", 0)) + int(s.get("errors", 0)) for s in suites)
skipped = sum(int(s.get("skipped", 0)) for s in suites)
print(total - failed - skipped, failed, skipped)
PY
}

value_of() { awk -v key="$1" '$1 == key { $1 = ""; sub(/^ /, ""); print; exit }' "$2"; }

check_platform() { # check_platform SUITE/ARCH: appends one line to RESULTS, and counts a failure in FAILED
    local platform=$1 suite=${1%/*} arch=${1#*/} start rootfs out status=ok
    local mode=native cpu cpu_env=()
    if needs_emulation "$arch"; then
        mode="emulated"
        cpu=$(qemu_cpu "$arch")
        if [[ -n $cpu ]]; then
            mode="emulated, qemu cpu $cpu"
            cpu_env=("QEMU_CPU=$cpu")
        fi
    fi
    start=$(now)
    log "$platform ($mode): root"
    root_for "$suite" "$arch"
    rootfs=$ROOTFS
    [[ -n $rootfs && -d $rootfs/usr ]] || fail "Expected a root file system for $platform, got '$rootfs'"
    echo "root: $rootfs"

    log "$platform: install (builds core/_kernels.c) and tests: ${TEST_ARGS[*]}"
    remove_tree "$rootfs$WORK"
    mkdir -p "$rootfs$WORK/src" "$rootfs$WORK/run"
    tar -x -C "$rootfs$WORK/src" -f "$SCRATCH/source.tar"
    # The tests and their configuration, without the sources: `import core` finds the installed wheel.
    cp -a "$rootfs$WORK/src/tests" "$rootfs$WORK/src/pyproject.toml" "$rootfs$WORK/run/"
    cp "$SCRATCH/test-requirements.txt" "$SCRATCH/check.sh" "$rootfs$WORK/"
    # The host's CA bundle (pip's trust, as outside) and resolver, fresh for each run.
    mkdir -p "$rootfs/etc/ssl/certs"
    if [[ -r $HOST_CA_BUNDLE ]]; then cp "$HOST_CA_BUNDLE" "$rootfs/etc/ssl/certs/ca-certificates.crt"; fi
    cp -L /etc/resolv.conf "$rootfs/etc/resolv.conf"
    out="$SCRATCH/$suite-$arch.out"
    if ! in_root "$rootfs" "${cpu_env[@]}" /bin/sh "$WORK/check.sh" "$WORK" "$PLATFORM_TIMEOUT" "${TEST_ARGS[@]}" \
        >"$out" 2>"$out.err"; then
        status="failed"
    fi
    cat "$out"
    [[ $status == ok ]] || tail -n 40 "$out.err" >&2

    local machine python gcc warnings kernels numpy_version tests="no test run" test_seconds pytest_status
    machine=$(value_of machine "$out")
    python=$(value_of python "$out")
    gcc=$(value_of gcc "$out")
    warnings=$(value_of compile_warnings "$out")
    kernels=$(value_of kernels "$out")
    numpy_version=$(value_of numpy "$out")
    test_seconds=$(value_of test_seconds "$out")
    pytest_status=$(value_of pytest_status "$out")
    if [[ -s $rootfs$WORK/junit.xml ]]; then
        local passed failed skipped
        read -r passed failed skipped < <(junit_counts "$rootfs$WORK/junit.xml")
        tests="$passed passed, $failed failed, $skipped skipped in ${test_seconds:-?}s"
        ((failed == 0)) || status=failed
        tail -n 15 "$rootfs$WORK/tests.log"
    fi
    [[ ${kernels%% *} == c ]] || status=failed
    [[ -n $pytest_status && $pytest_status == 0 ]] || status=failed
    local format='%-15s %s: %s (%s), Python %s, gcc %s (%s warnings), numpy %s, KERNELS %s; %s; %ss in all'
    # shellcheck disable=SC2059 # the format is the line above
    RESULTS+=("$(printf "$format" "$platform" "${status^^}" "${machine:-?}" "$mode" "${python:-?}" "${gcc:-?}" \
        "${warnings:-?}" "${numpy_version:-?}" "${kernels:-?}" "$tests" "$(seconds_since "$start" 0)")")
    echo "${RESULTS[-1]}"
    if [[ $status != ok ]]; then FAILED=$((FAILED + 1)); fi
}

for platform in "${PLATFORMS[@]}"; do
    check_platform "$platform"
done

log "Results (source $SOURCE_LABEL; tests: ${TEST_ARGS[*]})"
printf '%s\n' "${RESULTS[@]}"
((FAILED == 0)) || fail "$FAILED of ${#PLATFORMS[@]} platforms failed"
echo "all ${#PLATFORMS[@]} platforms passed"
