#!/usr/bin/env bash
# Container smoke test: builds the image and checks the running container.
#
# With no image registry reachable, it brings its own engine and base image:
#   1. starts a private dockerd (own scratch folder, no iptables, no bridge);
#   2. makes a Debian base image with debootstrap and imports it
#      (the root file system is cached between runs, see BASE_CACHE_DIR);
#   3. builds the Dockerfile on that base, timed, then rebuilds after a source
#      change to check that the dependency layer comes from the cache;
#   4. runs the image read-only (no tmpfs), with all capabilities dropped, as non-root;
#   5. waits for the Docker health check to report healthy;
#   6. calls /healthz, /readyz, /v1/formats (the C kernels in use) and /v1/convert (a valid body and an error);
#   7. loads /docs and checks that its assets come from the container itself;
#   8. stops the container with SIGTERM and checks it exits 0 within 10 s.
# Everything it starts is stopped by PID, and its scratch folder is removed.
#
# Needs root (dockerd, debootstrap, chroot) and the packages that
# scripts/install_system_deps.sh installs.
#
# Environment:
#   BASE_CACHE_DIR   where the base root file system is cached
#                    (default /var/cache/rotation-service-base; empty: no cache)
#   SMOKE_WORKERS    ROTATION_SERVICE_WORKERS for the smoke container (default 2)
set -euo pipefail

if ((EUID != 0)); then
    if command -v sudo >/dev/null 2>&1; then
        exec sudo --preserve-env=BASE_CACHE_DIR,SMOKE_WORKERS bash "$0" "$@"
    fi
    echo "Expected to run as root (or with sudo), got uid $EUID" >&2
    exit 1
fi

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SUITE=bookworm
BASE_IMAGE=local/debian:$SUITE
BASE_PACKAGES=(python3 python3-venv python3-pip)
BASE_RECIPE_VERSION=2 # bump to invalidate cached root file systems
BASE_CACHE_DIR=${BASE_CACHE_DIR-/var/cache/rotation-service-base}
IMAGE=rotation-service:smoke
SMOKE_WORKERS=${SMOKE_WORKERS:-2}
HOST_SOURCES=/etc/apt/sources.list.d/debian.sources
HOST_CA_BUNDLE=/etc/ssl/certs/ca-certificates.crt

# shellcheck source=scripts/common.sh
. "$ROOT/scripts/common.sh" # log, fail, now, seconds_since, deb822_mirror

for tool in dockerd docker debootstrap chroot python3 tar awk; do
    command -v "$tool" >/dev/null 2>&1 ||
        fail "Expected '$tool' on PATH; run scripts/install_system_deps.sh first"
done

# ---------------------------------------------------------------- clean-up --
SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/rotation-smoke.XXXXXX")
DOCKERD_PID=""
CONTAINER=""

stop_pid() { # stop_pid PID SECONDS: SIGTERM, then SIGKILL after SECONDS
    local pid=$1 limit=$2 waited=0
    kill -0 "$pid" 2>/dev/null || return 0
    kill -TERM "$pid" 2>/dev/null || return 0
    while kill -0 "$pid" 2>/dev/null && ((waited < limit * 10)); do
        sleep 0.1
        waited=$((waited + 1))
    done
    if kill -0 "$pid" 2>/dev/null; then
        echo "cleanup: PID $pid still running after ${limit}s, sending SIGKILL" >&2
        kill -KILL "$pid" 2>/dev/null || true
    fi
}

cleanup() {
    local rc=$?
    set +e
    trap - EXIT INT TERM
    if [[ -n $CONTAINER && -n $DOCKERD_PID ]]; then
        if ((rc != 0)); then
            echo "---- container logs (last 40 lines) ----" >&2
            docker logs --tail 40 "$CONTAINER" >&2 2>&1
        fi
        docker rm --force "$CONTAINER" >/dev/null 2>&1
    fi
    if [[ -n $DOCKERD_PID ]]; then
        if ((rc != 0)) && [[ -f $SCRATCH/dockerd.log ]]; then
            echo "---- dockerd log (last 20 lines) ----" >&2
            tail -n 20 "$SCRATCH/dockerd.log" >&2
        fi
        stop_pid "$DOCKERD_PID" 20
        wait "$DOCKERD_PID" 2>/dev/null
        # dockerd normally stops its own containerd; make sure, by its PID file.
        local containerd_pid
        containerd_pid=$(cat "$SCRATCH/exec/containerd/containerd.pid" 2>/dev/null)
        [[ -n $containerd_pid ]] && stop_pid "$containerd_pid" 10
    fi
    # Mounts left under the scratch folder (the engine's netns, overlays), deepest first.
    local mount_point
    awk -v prefix="$SCRATCH/" 'index($5, prefix) == 1 { print $5 }' /proc/self/mountinfo |
        sort -r | while read -r mount_point; do
        umount "$mount_point" 2>/dev/null || umount --lazy "$mount_point"
    done
    rm -rf "$SCRATCH"
    [[ -n $BASE_CACHE_DIR ]] && rm -f "$BASE_CACHE_DIR"/*.partial."$$"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ------------------------------------------------------------- 1. engine ----
log "Starting a private Docker engine in $SCRATCH"
mkdir -p "$SCRATCH/data" "$SCRATCH/exec" "$SCRATCH/client"
echo '{}' >"$SCRATCH/daemon.json"
dockerd \
    --config-file "$SCRATCH/daemon.json" \
    --host "unix://$SCRATCH/docker.sock" \
    --data-root "$SCRATCH/data" \
    --exec-root "$SCRATCH/exec" \
    --pidfile "$SCRATCH/dockerd.pid" \
    --iptables=false --ip-forward=false --ip-masq=false --bridge=none \
    >"$SCRATCH/dockerd.log" 2>&1 &
DOCKERD_PID=$!
export DOCKER_HOST="unix://$SCRATCH/docker.sock"
export DOCKER_CONFIG="$SCRATCH/client"
export DOCKER_BUILDKIT=0 # the engine has no BuildKit front end here; use the classic builder

for _ in $(seq 1 300); do
    docker info >/dev/null 2>&1 && break
    kill -0 "$DOCKERD_PID" 2>/dev/null || fail "Expected dockerd to keep running, it exited"
    sleep 0.1
done
docker info >/dev/null 2>&1 || fail "Expected the engine to answer 'docker info' within 30 s"
echo "engine: $(docker version --format 'server {{.Server.Version}}, client {{.Client.Version}}')"

# --------------------------------------------------------- 2. base image ----
debian_mirror() { deb822_mirror "$HOST_SOURCES" "$SUITE"; } # the stanza that serves $SUITE itself

build_rootfs_tar() { # build_rootfs_tar MIRROR OUTPUT_TAR
    local mirror=$1 output=$2 rootfs="$SCRATCH/rootfs"
    local in_root=(chroot "$rootfs" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root
        DEBIAN_FRONTEND=noninteractive LC_ALL=C.UTF-8)
    debootstrap --variant=minbase "$SUITE" "$rootfs" "$mirror" >"$SCRATCH/debootstrap.log" 2>&1 ||
        {
            tail -n 30 "$SCRATCH/debootstrap.log" >&2
            fail "Expected debootstrap to succeed"
        }
    # The host's apt set-up and CA bundle, so that apt and pip work inside as outside.
    rm -f "$rootfs/etc/apt/sources.list"
    cp "$HOST_SOURCES" "$rootfs/etc/apt/sources.list.d/"
    cp -a /etc/apt/apt.conf.d/. "$rootfs/etc/apt/apt.conf.d/"
    if [[ -r $HOST_CA_BUNDLE ]]; then
        mkdir -p "$rootfs/etc/ssl/certs" "$rootfs/usr/local/share/ca-certificates"
        cp "$HOST_CA_BUNDLE" "$rootfs/etc/ssl/certs/ca-certificates.crt"
        cp "$HOST_CA_BUNDLE" "$rootfs/usr/local/share/ca-certificates/host-ca-bundle.crt"
    fi
    {
        "${in_root[@]}" apt-get update &&
            "${in_root[@]}" apt-get install -y --no-install-recommends "${BASE_PACKAGES[@]}" &&
            "${in_root[@]}" apt-get clean
    } >>"$SCRATCH/debootstrap.log" 2>&1 || {
        tail -n 30 "$SCRATCH/debootstrap.log" >&2
        fail "Expected ${BASE_PACKAGES[*]} to install in the base root file system"
    }
    rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/*.bin "$rootfs"/tmp/* \
        "$rootfs"/usr/share/doc/* "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/*
    tar -C "$rootfs" --numeric-owner --exclude='./dev/*' --exclude='./proc/*' --exclude='./sys/*' \
        -cf "$output.partial.$$" .
    mv "$output.partial.$$" "$output"
    rm -rf "$rootfs"
}

log "Making the base image $BASE_IMAGE"
base_start=$(now)
MIRROR=$(debian_mirror)
[[ -n $MIRROR ]] || fail "Expected a URIs: line for suite $SUITE in $HOST_SOURCES"
key=$(printf '%s\n' "$BASE_RECIPE_VERSION" "$SUITE" "$MIRROR" "${BASE_PACKAGES[*]}" "$(uname -m)" |
    sha256sum | cut -c1-16)
if [[ -n $BASE_CACHE_DIR ]]; then
    mkdir -p "$BASE_CACHE_DIR"
    rootfs_tar="$BASE_CACHE_DIR/debian-$SUITE-python-$key.tar"
else
    rootfs_tar="$SCRATCH/debian-$SUITE-python-$key.tar"
fi
if [[ -s $rootfs_tar ]]; then
    base_source="cached root file system"
else
    base_source="debootstrap (cold)"
    if [[ -n $BASE_CACHE_DIR ]]; then # drop root file systems of older recipes
        find "$BASE_CACHE_DIR" -maxdepth 1 -name "debian-$SUITE-python-*.tar" -delete
    fi
    build_rootfs_tar "$MIRROR" "$rootfs_tar"
fi
docker import - "$BASE_IMAGE" <"$rootfs_tar" >/dev/null
base_seconds=$(seconds_since "$base_start")
echo "base image: from $base_source in ${base_seconds}s"

# ---------------------------------------------------------------- 3. build --
log "Building $IMAGE (cold: empty layer cache)"
build_start=$(now)
docker build --network host --build-arg "BASE=$BASE_IMAGE" -t "$IMAGE" "$ROOT" \
    >"$SCRATCH/build.log" 2>&1 || {
    tail -n 40 "$SCRATCH/build.log" >&2
    fail "Expected docker build to succeed"
}
build_seconds=$(seconds_since "$build_start")
echo "build (cold): ${build_seconds}s"

log "Rebuilding after a source change (warm: the dependency layer should be cached)"
context="$SCRATCH/context"
mkdir -p "$context"
(cd "$ROOT" && cp -a Dockerfile .dockerignore pyproject.toml core service "$context/")
[[ -f $ROOT/README.md ]] && cp -a "$ROOT/README.md" "$context/"
printf '\n# smoke-test rebuild marker\n' >>"$context/service/__init__.py"
rebuild_start=$(now)
docker build --network host --build-arg "BASE=$BASE_IMAGE" -t rotation-service:smoke-rebuild "$context" \
    >"$SCRATCH/rebuild.log" 2>&1 || {
    tail -n 40 "$SCRATCH/rebuild.log" >&2
    fail "Expected the rebuild to succeed"
}
rebuild_seconds=$(seconds_since "$rebuild_start")
step_cached() { # step_cached LOG PATTERN: did the step whose instruction matches PATTERN hit the cache?
    awk -v pattern="$2" '
        /^Step [0-9]+\/[0-9]+ : / { in_step = index($0, pattern) > 0; next }
        in_step && /Using cache/ { cached = 1 }
        END { exit cached ? 0 : 1 }
    ' "$1"
}
step_cached "$SCRATCH/rebuild.log" "-r /tmp/requirements.txt" ||
    fail "Expected the dependency layer to come from the cache after a source change"
step_cached "$SCRATCH/rebuild.log" "--no-deps /src" &&
    fail "Expected the package layer to be rebuilt after a source change"
echo "build (warm, source changed): ${rebuild_seconds}s; dependency layer cached"
docker image rm rotation-service:smoke-rebuild >/dev/null

image_bytes=$(docker image inspect --format '{{.Size}}' "$IMAGE")
base_bytes=$(docker image inspect --format '{{.Size}}' "$BASE_IMAGE")
mib() { awk -v b="$1" 'BEGIN { printf "%.1f", b / 1048576 }'; }
echo "image size: $(mib "$image_bytes") MiB (base $(mib "$base_bytes") MiB, app layers $(mib $((image_bytes - base_bytes))) MiB)"

# ------------------------------------------------------------------ 4. run --
PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
BASE_URL="http://127.0.0.1:$PORT"
log "Running $IMAGE read-only on $BASE_URL"
docker image inspect --format '{{range .Config.Env}}{{println .}}{{end}}' "$IMAGE" |
    grep -qx 'ROTATION_SERVICE_HOST=0.0.0.0' ||
    fail "Expected the image to set ROTATION_SERVICE_HOST=0.0.0.0"
# On the host network, listen on loopback only (the image's own default is 0.0.0.0).
# No tmpfs at all: the service writes nothing to disk, so a read-only root is enough.
CONTAINER=$(docker run --detach --name "rotation-smoke-$$" \
    --read-only \
    --cap-drop ALL --security-opt no-new-privileges \
    --network host \
    --env ROTATION_SERVICE_HOST=127.0.0.1 \
    --env "ROTATION_SERVICE_PORT=$PORT" \
    --env "ROTATION_SERVICE_WORKERS=$SMOKE_WORKERS" \
    --health-interval 1s --health-timeout 5s --health-retries 3 \
    "$IMAGE")

image_user=$(docker image inspect --format '{{.Config.User}}' "$IMAGE")
case ${image_user%%:*} in
"" | 0 | root) fail "Expected the image to set a non-root USER, got '$image_user'" ;;
esac
uid=$(docker exec "$CONTAINER" python -c 'import os; print(os.getuid())')
[[ $uid =~ ^[0-9]+$ && $uid != 0 ]] || fail "Expected the process to run as non-root, got uid '$uid'"
echo "user: image USER $image_user, process uid $uid"
if docker exec "$CONTAINER" python -c 'open("/opt/venv/smoke-write-test", "w")' 2>/dev/null; then
    fail "Expected the root file system to be read-only"
fi

# --------------------------------------------------------------- 5. health --
log "Waiting for the health check"
health_start=$(now)
status=""
for _ in $(seq 1 120); do
    status=$(docker inspect --format '{{.State.Status}} {{if .State.Health}}{{.State.Health.Status}}{{end}}' "$CONTAINER")
    [[ $status == "running healthy" ]] && break
    [[ $status == running* ]] || fail "Expected the container to keep running, got '$status'"
    sleep 0.5
done
[[ $status == "running healthy" ]] || fail "Expected the container to become healthy within 60 s, got '$status'"
echo "healthy after $(seconds_since "$health_start")s"

# ------------------------------------------------------ 6.-7. HTTP checks --
log "Checking the API and the docs page"
python3 - "$BASE_URL" <<'PY'
import json
import re
import sys
import urllib.error
import urllib.parse
import urllib.request

BASE_URL = sys.argv[1]
failures = []


def request(method, path, body=None):
    headers = {"Accept": "application/json, application/problem+json, */*"}
    data = None
    if body is not None:
        data = json.dumps(body).encode()
        headers["Content-Type"] = "application/json"
    req = urllib.request.Request(urllib.parse.urljoin(BASE_URL, path), data=data, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=10) as response:
            return response.status, response.headers.get("Content-Type", ""), response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.headers.get("Content-Type", ""), error.read()


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)
    return condition


def json_of(raw):
    try:
        return json.loads(raw)
    except ValueError:
        return None


status, ctype, raw = request("GET", "/healthz")
check(status == 200 and json_of(raw) == {"status": "ok"},
      f'Expected GET /healthz -> 200 {{"status":"ok"}}, got {status} {raw[:200]!r}')

status, ctype, raw = request("GET", "/readyz")
check(status == 200, f"Expected GET /readyz -> 200, got {status} {raw[:200]!r}")

valid = {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "to": {"format": "matrix"}}
status, ctype, raw = request("POST", "/v1/convert", valid)
body = json_of(raw)
if check(status == 200 and ctype.startswith("application/json") and isinstance(body, dict),
         f"Expected POST /v1/convert (identity) -> 200 JSON, got {status} {ctype} {raw[:300]!r}"):
    rotation = body.get("rotation") or {}
    matrix = rotation.get("matrix")
    identity = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    close = (isinstance(matrix, list) and len(matrix) == 3
             and all(isinstance(row, list) and len(row) == 3 for row in matrix)
             and all(abs(matrix[i][j] - identity[i][j]) < 1e-12 for i in range(3) for j in range(3)))
    check(rotation.get("format") == "matrix" and close,
          f"Expected an identity matrix rotation, got {rotation!r}")
    check(body.get("warnings") == [], f"Expected no warnings, got {body.get('warnings')!r}")

status, ctype, raw = request("GET", "/v1/formats")
catalogue = json_of(raw) or {}
check(status == 200 and catalogue.get("kernels") == "c",
      f"Expected the image to run the core's C kernels (kernels: c in /v1/formats), got {catalogue.get('kernels')!r}")

zero = {"rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}, "to": {"format": "matrix"}}
status, ctype, raw = request("POST", "/v1/convert", zero)
problem = json_of(raw)
check(status == 422 and ctype.startswith("application/problem+json") and isinstance(problem, dict),
      f"Expected POST /v1/convert (zero quaternion) -> 422 problem+json, got {status} {ctype} {raw[:300]!r}")
if isinstance(problem, dict):
    check(problem.get("status", 422) == 422 and bool(problem.get("title") or problem.get("detail")),
          f"Expected a problem with status 422 and a title or detail, got {problem!r}")

status, ctype, raw = request("GET", "/docs")
html = raw.decode("utf-8", "replace")
if check(status == 200 and ctype.startswith("text/html"), f"Expected GET /docs -> 200 HTML, got {status} {ctype}"):
    external = sorted({url for url in re.findall(r"""https?://[^\s"'<>)]+""", html)
                       if urllib.parse.urlsplit(url).hostname not in ("127.0.0.1", "localhost")})
    check(not external, f"Expected no external URL in /docs, got {external}")
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']+)["']""", html)
    local_assets = sorted({urllib.parse.urljoin(BASE_URL + "/docs", ref) for ref in refs
                           if urllib.parse.urlsplit(urllib.parse.urljoin(BASE_URL + "/docs", ref)).path.startswith("/static/")})
    check(any(url.endswith(".js") for url in local_assets) and any(url.endswith(".css") for url in local_assets),
          f"Expected /docs to load its script and style sheet from /static/..., got {refs}")
    for url in local_assets:
        status, ctype, raw = request("GET", url)
        check(status == 200 and len(raw) > 0, f"Expected GET {urllib.parse.urlsplit(url).path} -> 200, got {status} ({len(raw)} bytes)")

status, ctype, raw = request("GET", "/openapi.json")
check(status == 200 and "openapi" in (json_of(raw) or {}), f"Expected GET /openapi.json -> 200 OpenAPI document, got {status}")

sys.exit(1 if failures else 0)
PY

# ----------------------------------------------------------------- 8. stop --
log "Stopping with SIGTERM"
stop_start=$(now)
docker stop --time 10 "$CONTAINER" >/dev/null
stop_seconds=$(seconds_since "$stop_start")
read -r exit_code oom < <(docker inspect --format '{{.State.ExitCode}} {{.State.OOMKilled}}' "$CONTAINER")
[[ $exit_code == 0 && $oom == false ]] ||
    fail "Expected a clean exit (code 0) on SIGTERM, got code $exit_code (OOM killed: $oom) after ${stop_seconds}s"
awk -v s="$stop_seconds" 'BEGIN { exit !(s < 10) }' ||
    fail "Expected the container to stop within 10 s of SIGTERM, took ${stop_seconds}s"
if docker logs "$CONTAINER" 2>&1 | grep -q 'Traceback (most recent call last)'; then
    docker logs "$CONTAINER" 2>&1 | tail -n 40 >&2
    fail "Expected no traceback in the container log"
fi
echo "stopped cleanly (exit code 0) in ${stop_seconds}s"

mkdir -p "$ROOT/artifacts"
cat >"$ROOT/artifacts/docker_smoke.json" <<JSON
{
  "base_image_seconds": $base_seconds,
  "base_image_source": "$base_source",
  "build_cold_seconds": $build_seconds,
  "build_warm_seconds": $rebuild_seconds,
  "image_bytes": $image_bytes,
  "base_image_bytes": $base_bytes,
  "stop_seconds": $stop_seconds
}
JSON

log "Container smoke test passed"
echo "build time: ${build_seconds}s cold, ${rebuild_seconds}s warm (source change); base image ${base_seconds}s ($base_source)"
echo "image size: $(mib "$image_bytes") MiB"
