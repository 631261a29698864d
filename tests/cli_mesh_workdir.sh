#!/usr/bin/env bash
# usvs mesh writes only its --out file: nothing in the working directory, on success (an
# integer iso on an integer image, where Mesh_3 once failed and dumped its triangulation
# there) and on failure. Usage: cli_mesh_workdir.sh USVS VOLUME
set -u
usvs=$(realpath "$1") volume=$(realpath "$2")
work=$(mktemp -d) out=$(mktemp -d)
trap 'rm -rf "$work" "$out"' EXIT
cd "$work" || exit 1
fail=0
check() {  # expected-status description args...
  local want="$1" what="$2"
  shift 2
  "$usvs" mesh --volume "$volume" "$@" > "$out/stdout" 2> "$out/stderr"
  local rc=$?
  if [ "$rc" != "$want" ]; then echo "FAIL $what: exit $rc, want $want"; cat "$out/stderr"; fail=1; fi
  if [ -n "$(ls -A "$work")" ]; then echo "FAIL $what: left in the working directory: $(ls -A "$work")"; fail=1; rm -rf "${work:?}"/*; fi
}
check 0 "integer iso 100" --iso 100 --out "$out/m.ply"
[ -s "$out/m.ply" ] || { echo "FAIL: no mesh written"; fail=1; }
check 0 "integer iso 100, json" --iso 100 --out "$out/m.off" --json --keep-pieces all
check 0 "label 100" --label 100 --out "$out/m.stl"
check 2 "nothing above the iso" --iso 1000 --out "$out/bad.ply"
check 2 "both iso and label" --iso 100 --label 100 --out "$out/bad.ply"
check 2 "bad --keep-pieces" --iso 100 --keep-pieces 7 --out "$out/bad.ply"
[ -e "$out/bad.ply" ] && { echo "FAIL: a mesh was written on failure"; fail=1; }
[ "$fail" = 0 ] && echo "ok: nothing left in the working directory"
exit "$fail"
