#!/usr/bin/env bash
# Rebuild src/infantroll/data/inspector/vendor.min.js: three.js (+ OrbitControls) and uPlot,
# pinned, bundled into one minified ES module by esbuild (pinned). three.js 0.187 ships no
# minified build, and bundling only the classes the viewer imports keeps the file small.
# Needs node/npm and the npm registry. Prints the sha256 recorded in docs/inspect.md.
set -euo pipefail
THREE=0.187.0 UPLOT=1.6.32 ESBUILD=0.25.0
root="$(cd "$(dirname "$0")/.." && pwd)"
out="$root/src/infantroll/data/inspector"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE" "uplot@$UPLOT" "esbuild@$ESBUILD"
cat > entry.js <<'JS'
export { AmbientLight, BoxGeometry, CapsuleGeometry, Color, CylinderGeometry, DirectionalLight,
  GridHelper, Group, HemisphereLight, Mesh, MeshStandardMaterial, PerspectiveCamera,
  PlaneGeometry, Quaternion, Scene, Vector3, WebGLRenderer, ArrowHelper, SphereGeometry,
  DoubleSide } from 'three';
export { OrbitControls } from 'three/addons/controls/OrbitControls.js';
export { default as uPlot } from 'uplot';
JS
node_modules/.bin/esbuild entry.js --bundle --minify --format=esm --target=es2020 \
  --legal-comments=inline \
  --banner:js="/*! infantroll inspector vendor bundle (tools/vendor_js.sh): three.js $THREE (c) three.js authors, MIT; uPlot $UPLOT (c) Leon Sorokin, MIT */" \
  --outfile="$out/vendor.min.js" --log-level=warning
cp node_modules/uplot/dist/uPlot.min.css "$out/uPlot.min.css"
cd "$out" && sha256sum vendor.min.js uPlot.min.css && wc -c vendor.min.js uPlot.min.css
