#!/usr/bin/env bash
# The checking stages of `make test`, `make check`, `make pytest` and `make lint`, with the independent ones side
# by side, each timed, and every stage run even when one before it fails.
#
#   --smoke   the container smoke test (scripts/docker_smoke.sh) starts first, in the background: most of its
#             time is spent waiting on debootstrap, the package registry and the engine, and its checks allow
#             seconds where it needs a fraction of one;
#   --lint    the lint gate: ruff check, ruff format --check, mypy (strict on core/, service/, rotation_client/);
#   --pytest  pytest, in two passes:
#             1. every test but the gates on PYTEST_WORKERS processes (pytest-xdist, --dist loadfile: a file's
#                tests stay in one process, with their module's server or browser), and beside it, in a process
#                of its own, the schema fuzzing (OWN_PROCESS: schemathesis's cases of one operation share a node
#                id, which pytest-xdist cannot hand out);
#             2. once everything else has ended, the latency, load and memory gates (marked serial) alone, since
#                their margins assume the machine's cores are theirs.
#   --narrow EXPR   a marker expression ending in "and " that narrows every pytest run (make check)
#   --name NAME     the name the summary line starts with (default: the script's)
#
# A background stage's output goes to a log, printed whole when the stage has ended. A pytest run that collects
# no test (exit 5) counts as a failure. The last line gives each stage's exit status and seconds; the exit status
# is 0 only when every stage passed.
#
# Environment: VENV (default .venv), PYTEST_WORKERS (default 2), SMOKE_COMMAND (default: bash
# scripts/docker_smoke.sh; the tests put a stand-in there).
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT" || exit 2

VENV=${VENV:-.venv}
PYTHON=$VENV/bin/python
PYTEST_WORKERS=${PYTEST_WORKERS:-2}
read -r -a SMOKE_COMMAND <<<"${SMOKE_COMMAND:-bash scripts/docker_smoke.sh}"
OWN_PROCESS=(tests/reliability/test_fuzz_schema.py)

lint=0 pytest=0 smoke=0 narrow="" name=${0##*/}
while (($#)); do
    case $1 in
    --lint) lint=1 ;;
    --pytest) pytest=1 ;;
    --smoke) smoke=1 ;;
    --narrow) narrow=${2?--narrow needs a marker expression} && shift ;;
    --name) name=${2?--name needs a name} && shift ;;
    *)
        echo "run_checks.sh: unknown argument '$1' (expected --lint, --pytest, --smoke, --narrow EXPR, --name NAME)" >&2
        exit 2
        ;;
    esac
    shift
done
((lint || pytest || smoke)) || { echo "run_checks.sh: expected at least one of --lint, --pytest, --smoke" >&2 && exit 2; }

LOGS=$(mktemp -d "${TMPDIR:-/tmp}/rotation-checks.XXXXXX")
declare -A PIDS=()
cleanup() { # on an early exit: the background stages' commands first, then their subshells
    local pid
    for pid in "${PIDS[@]}"; do
        pkill -TERM -P "$pid" 2>/dev/null
        kill -TERM "$pid" 2>/dev/null
    done
    wait 2>/dev/null
    rm -rf "$LOGS"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

start_stage() { # start_stage NAME COMMAND...: COMMAND in the background, stdin closed, output to NAME's log
    local stage=$1
    shift
    (
        begin=$SECONDS
        "$@" >"$LOGS/$stage.log" 2>&1 </dev/null
        rc=$?
        echo "$rc $((SECONDS - begin))" >"$LOGS/$stage.status"
    ) &
    PIDS[$stage]=$!
}

finish_stage() { # finish_stage NAME TITLE: waits for NAME, prints its log; sets stage_rc and stage_s
    wait "${PIDS[$1]}"
    unset "PIDS[$1]"
    read -r stage_rc stage_s <"$LOGS/$1.status" || { stage_rc=1 stage_s=0; }
    printf '\n==> %s (exit %s, %s s)\n' "$2" "$stage_rc" "$stage_s"
    cat "$LOGS/$1.log"
    printf '<== %s\n' "$2"
}

pytest_rc=0
pytest_status() { # pytest_status RC WHAT: keeps the first failing run's status in pytest_rc
    if (($1 == 5)); then echo "$name: $2 collected no tests; that counts as a failure" >&2; fi
    if (($1 != 0 && pytest_rc == 0)); then pytest_rc=$1; fi
}

start=$SECONDS
statuses=() seconds=()

if ((smoke)); then start_stage smoke "${SMOKE_COMMAND[@]}"; fi

if ((lint)); then
    lint_rc=0 lint_start=$SECONDS
    "$VENV/bin/ruff" check . || lint_rc=1
    "$VENV/bin/ruff" format --check . || lint_rc=1
    "$VENV/bin/mypy" || lint_rc=1
    statuses+=("lint exit $lint_rc")
    seconds+=("lint $((SECONDS - lint_start)) s")
fi

if ((pytest)); then
    ignore=()
    for path in "${OWN_PROCESS[@]}"; do ignore+=("--ignore=$path"); done
    start_stage fuzz "$PYTHON" -m pytest "${OWN_PROCESS[@]}" -m "${narrow}not serial" -p no:xdist
    parallel_start=$SECONDS
    "$PYTHON" -m pytest tests "${ignore[@]}" -m "${narrow}not serial" -n "$PYTEST_WORKERS" --dist loadfile
    pytest_status $? "the parallel pass"
    parallel_s=$((SECONDS - parallel_start))
    finish_stage fuzz "pytest ${OWN_PROCESS[*]} (beside the parallel pass)"
    pytest_status "$stage_rc" "the schema fuzzing"
    seconds+=("parallel pass $parallel_s s with the schema fuzzing beside it ($stage_s s)")
fi

if ((smoke)); then # before the gates, which want the machine to themselves
    finish_stage smoke "${SMOKE_COMMAND[*]} (beside lint and the parallel pass)"
    smoke_rc=$stage_rc
    seconds+=("container smoke test $stage_s s beside them")
fi

if ((pytest)); then
    serial_start=$SECONDS
    "$PYTHON" -m pytest tests "${ignore[@]}" -m "${narrow}serial"
    pytest_status $? "the serial pass"
    statuses+=("pytest exit $pytest_rc")
    seconds+=("serial pass $((SECONDS - serial_start)) s")
fi
if ((smoke)); then statuses+=("container smoke test exit $smoke_rc"); fi

joined() { # joined SEPARATOR ITEM...
    local separator=$1 out=$2 item
    shift 2
    for item; do out+=$separator$item; done
    echo "$out"
}
echo "$name: $(joined ', ' "${statuses[@]}")"
echo "$name: $(joined '; ' "${seconds[@]}"); $((SECONDS - start)) s in all"
((${lint_rc:-0} == 0 && pytest_rc == 0 && ${smoke_rc:-0} == 0))
