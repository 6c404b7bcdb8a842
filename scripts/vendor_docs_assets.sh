#!/usr/bin/env bash
# Vendor the Swagger UI and ReDoc assets into service/static/docs/.
#
# FastAPI's default docs pages load their JavaScript and CSS from public CDNs,
# which gives a blank page on a machine without internet access. This script
# fetches the assets with `npm pack` (the npm registry only), keeps the license
# files, removes ReDoc's hard-coded CDN logo URL and the source-map comments,
# and fails if any CDN host is still referenced.
#
# Usage: scripts/vendor_docs_assets.sh
#   SWAGGER_UI_VERSION (default 5.36.0; falls back to the newest 5.x)
#   REDOC_VERSION      (default ~2.5.0, the newest 2.5.x; ReDoc 3 is an ES module
#                       that get_redoc_html cannot load)
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$repo_root/service/static/docs"
swagger_version="${SWAGGER_UI_VERSION:-5.36.0}"
redoc_version="${REDOC_VERSION:-~2.5.0}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

pack() {
    # Print the tarball name that `npm pack` wrote into $work.
    (cd "$work" && npm pack --silent "$1" | tail -n 1)
}

swagger_tgz="$(pack "swagger-ui-dist@$swagger_version" 2>/dev/null || true)"
if [[ -z "$swagger_tgz" || ! -f "$work/$swagger_tgz" ]]; then
    echo "swagger-ui-dist@$swagger_version unavailable; using the newest 5.x" >&2
    swagger_tgz="$(pack "swagger-ui-dist@5")"
fi
redoc_tgz="$(pack "redoc@$redoc_version")"

mkdir -p "$work/swagger" "$work/redoc"
tar -xzf "$work/$swagger_tgz" -C "$work/swagger"
tar -xzf "$work/$redoc_tgz" -C "$work/redoc"
swagger="$work/swagger/package"
redoc="$work/redoc/package"

rm -rf "$dest"
mkdir -p "$dest"
cp "$swagger/swagger-ui-bundle.js" "$swagger/swagger-ui.css" "$swagger/favicon-32x32.png" "$dest/"
cp "$swagger/LICENSE" "$dest/swagger-ui-LICENSE"
[[ -f "$swagger/NOTICE" ]] && cp "$swagger/NOTICE" "$dest/swagger-ui-NOTICE"
cp "$swagger/swagger-ui-bundle.js.LICENSE.txt" "$dest/"
cp "$redoc/bundles/redoc.standalone.js" "$dest/"
cp "$redoc/LICENSE" "$dest/redoc-LICENSE"
cp "$redoc/bundles/redoc.standalone.js.LICENSE.txt" "$dest/"

# ReDoc 2.x shows a logo from its CDN; an empty data: URL keeps the page offline.
sed -i 's#https://cdn\.redoc\.ly/redoc/logo-mini\.svg#data:image/svg+xml,%3Csvg xmlns=%22http://www.w3.org/2000/svg%22/%3E#g' \
    "$dest/redoc.standalone.js"
# The .map files are not vendored, so drop the comments that point at them.
sed -i -e '/^\/\/# sourceMappingURL=/d' "$dest/redoc.standalone.js" "$dest/swagger-ui-bundle.js"
sed -i -e 's#/\*\# sourceMappingURL=[^*]*\*/##' "$dest/swagger-ui.css"

swagger_resolved="$(node -p "require('$swagger/package.json').version")"
redoc_resolved="$(node -p "require('$redoc/package.json').version")"
cat > "$dest/VERSIONS" <<EOF
swagger-ui-dist $swagger_resolved
redoc $redoc_resolved
Refresh with scripts/vendor_docs_assets.sh; do not edit these files by hand.
EOF

if grep -lE 'cdn\.jsdelivr|unpkg\.com|unpkg|cdn\.redoc\.ly|fonts\.googleapis' \
        "$dest"/*.js "$dest"/*.css; then
    echo "error: a CDN host is still referenced in the files above" >&2
    exit 1
fi
if grep -lE '^//# sourceMappingURL=|^/\*# sourceMappingURL=' "$dest"/*.js "$dest"/*.css; then
    echo "error: a source-map comment is left in the files above" >&2
    exit 1
fi

echo "vendored swagger-ui-dist $swagger_resolved and redoc $redoc_resolved into ${dest#"$repo_root"/}"
