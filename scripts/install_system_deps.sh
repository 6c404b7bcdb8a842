#!/usr/bin/env bash
# Installs the Debian packages that the test suite and the container smoke test need.
#
# Usage: scripts/install_system_deps.sh [PACKAGE...]
#
# With no argument it installs the full set (browser, browser driver, container
# engine, debootstrap, load generator, a C compiler for the core's kernels, and qemu's user-mode emulators, which
# run the kernels' baseline builds on an emulated CPU without AVX2: tests/test_baseline_cpu.py). It is idempotent: packages already
# installed are skipped, and `apt-get update` runs once, only when something is
# missing. It uses sudo only when not run as root.
set -euo pipefail

DEFAULT_PACKAGES=(chromium chromium-driver docker.io debootstrap wrk gcc libc6-dev qemu-user-static)

if (($# > 0)); then
    packages=("$@")
else
    packages=("${DEFAULT_PACKAGES[@]}")
fi

is_installed() {
    dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null | grep -qx installed
}

missing=()
for package in "${packages[@]}"; do
    if ! is_installed "$package"; then
        missing+=("$package")
    fi
done

if ((${#missing[@]} == 0)); then
    echo "system packages: all present (${packages[*]})"
    exit 0
fi

if ((EUID == 0)); then
    as_root=()
elif command -v sudo >/dev/null 2>&1; then
    as_root=(sudo)
else
    echo "Expected root or sudo to install: ${missing[*]}" >&2
    exit 1
fi

echo "system packages: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get -o DPkg::Lock::Timeout=600 update
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y "${missing[@]}"
echo "system packages: installed ${#missing[@]} in ${SECONDS} s"
