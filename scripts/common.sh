# shellcheck shell=bash
# Sourced by scripts/docker_smoke.sh and scripts/check_platforms.sh: their messages, timings, and the Debian mirror
# that both build roots from with debootstrap (the archive this host's apt already uses, the only one a machine
# with no other internet can reach).

log() { printf '\n==> %s\n' "$*"; }
fail() {
    printf 'FAIL: %s\n' "$*" >&2
    exit 1
}
now() { date +%s.%N; }
# seconds_since START [DECIMALS]: the seconds since START (from now), with DECIMALS digits (default 1)
seconds_since() {
    awk -v start="$1" -v end="$(now)" -v digits="${2:-1}" 'BEGIN { printf "%." digits "f", end - start }'
}

# deb822_mirror SOURCES SUITE: the first URI of a deb822 stanza in SOURCES whose Suites: line names SUITE; nothing
# when SOURCES is unreadable or no stanza names it.
deb822_mirror() {
    [[ -r $1 ]] || return 0
    awk -v suite="$2" '
        function flush() { if (uri != "" && found && !printed) { print uri; printed = 1 } uri = ""; found = 0 }
        /^[[:space:]]*#/ { next }
        /^[[:space:]]*$/ { flush(); next }
        tolower($1) == "uris:" { uri = $2 }
        tolower($1) == "suites:" { for (i = 2; i <= NF; i++) if ($i == suite) found = 1 }
        END { flush() }
    ' "$1"
}
