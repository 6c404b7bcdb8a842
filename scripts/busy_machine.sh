#!/usr/bin/env bash
# Runs pytest arguments N times while every core is kept busy by a CPU hog, to show that the
# timing-sensitive tests (faults, browser) hold on a loaded machine. The hogs are stopped by PID.
#
# Usage: scripts/busy_machine.sh [-n RUNS] [PYTEST ARGS...]
#   default: 3 runs of tests/reliability/test_faults.py and the browser tests
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

runs=3
if [[ "${1:-}" == "-n" ]]; then
    runs=$2
    shift 2
fi
if (($# == 0)); then
    set -- tests/reliability/test_faults.py tests/service/test_docs_browser.py tests/service/test_playground_browser.py
fi
python=${PYTHON:-.venv/bin/python}

hogs=()
stop_hogs() {
    for pid in "${hogs[@]}"; do kill "$pid" 2>/dev/null || true; done
}
trap stop_hogs EXIT
for _ in $(seq "$(nproc)"); do
    "$python" -c 'while True: pass' &
    hogs+=($!)
done
echo "busy_machine: ${#hogs[@]} CPU hogs (PIDs ${hogs[*]}), $runs runs of: $*"

failed=0
for run in $(seq "$runs"); do
    if "$python" -m pytest -m '' -q -p no:cacheprovider "$@"; then
        echo "busy_machine: run $run of $runs passed"
    else
        echo "busy_machine: run $run of $runs FAILED"
        failed=$((failed + 1))
    fi
done
echo "busy_machine: $((runs - failed)) passed, $failed failed"
((failed == 0))
