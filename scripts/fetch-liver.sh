#!/usr/bin/env bash
# Fetches CGAL's labelled liver image (liver.inr.gz: 438 x 353 x 165 voxels of 0.62 x 0.62 x
# 1.33 mm, values 0/84/85/127/255) from Debian's libcgal-demo package into build/data/; it is
# not part of this repository (examples/liver/ refers to it there). Needs apt (apt-get download).
set -euo pipefail
cd "$(dirname "$0")/.."
out=build/data/liver.inr.gz
if [ -s "$out" ]; then echo "$out"; exit 0; fi
mkdir -p build/data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && apt-get download libcgal-demo >/dev/null 2>&1) || { apt-get update >/dev/null && (cd "$tmp" && apt-get download libcgal-demo >/dev/null); }
dpkg-deb -x "$tmp"/libcgal-demo_*.deb "$tmp/x"
tar -xzf "$tmp/x/usr/share/doc/libcgal-dev/data.tar.gz" -C "$tmp" data/images/liver.inr.gz
cp "$tmp/data/images/liver.inr.gz" "$out"
echo "$out"
