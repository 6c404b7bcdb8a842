#!/usr/bin/env bash
# Vendor three.js into service/static/playground/vendor/ for the /playground page.
#
# The page must work with no internet access, so three.js is served by the
# service itself. This script fetches the npm package with `npm pack` (the npm
# registry only), copies its ES-module build (three.module.js, and
# three.core.js, which it imports since r170) and OrbitControls, rewrites
# OrbitControls' bare `from 'three'` import to the vendored file (no import map,
# so the page's CSP needs no inline script), keeps the licence, and fails if any
# CDN host or source-map comment is left.
#
# Usage: scripts/vendor_playground_assets.sh
#   THREE_VERSION (default 0.187.0; any npm version spec, e.g. "latest")
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$repo_root/service/static/playground/vendor"
three_version="${THREE_VERSION:-0.187.0}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

tgz="$(cd "$work" && npm pack --silent "three@$three_version" | tail -n 1)"
tar -xzf "$work/$tgz" -C "$work"
three="$work/package"

rm -rf "$dest"
mkdir -p "$dest"
cp "$three/build/three.module.js" "$dest/"
if grep -q "from './three.core.js'" "$three/build/three.module.js"; then
    cp "$three/build/three.core.js" "$dest/"
fi
cp "$three/examples/jsm/controls/OrbitControls.js" "$dest/"
sed -i "s#from 'three';#from './three.module.js';#" "$dest/OrbitControls.js"
cp "$three/LICENSE" "$dest/three-LICENSE"
sed -i -e '/^\/\/# sourceMappingURL=/d' "$dest"/*.js

resolved="$(node -p "require('$three/package.json').version")"
cat > "$dest/VERSIONS" <<EOF
three $resolved (build/three.module.js, build/three.core.js, examples/jsm/controls/OrbitControls.js)
Refresh with scripts/vendor_playground_assets.sh; do not edit these files by hand.
EOF

if grep -lE "from ['\"]three['\"]" "$dest"/*.js; then
    echo "error: a bare 'three' import is left in the files above (the page has no import map)" >&2
    exit 1
fi
if grep -lE 'cdn\.jsdelivr|unpkg\.com|unpkg|cdnjs|gstatic\.com|googleapis|esm\.sh|skypack' "$dest"/*.js; then
    echo "error: a CDN host is still referenced in the files above" >&2
    exit 1
fi
if grep -lE '^//# sourceMappingURL=' "$dest"/*.js; then
    echo "error: a source-map comment is left in the files above" >&2
    exit 1
fi

echo "vendored three $resolved into ${dest#"$repo_root"/}"
