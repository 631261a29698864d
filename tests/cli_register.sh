#!/usr/bin/env bash
# usvs register / table beyond bad input (docs/cli.md): a start where a plane misses the object
# runs the search (exit 0 or 1, said in the JSON), and a table goes on past a case that fails,
# marks it and exits 1.
# Usage: cli_register.sh USVS_BINARY SCRATCH_DIR
set -u
usvs=${1:?usage: cli_register.sh USVS_BINARY SCRATCH_DIR}
dir=${2:?usage: cli_register.sh USVS_BINARY SCRATCH_DIR}
case $usvs in /*) ;; *) usvs=$PWD/$usvs ;; esac
rm -rf "$dir"
mkdir -p "$dir"
cd "$dir" || exit 1
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# A closed octahedron |x| + |y| + |z| <= 20.
{
  echo "OFF"
  echo "6 8 0"
  printf '%s\n' "20 0 0" "-20 0 0" "0 20 0" "0 -20 0" "0 0 20" "0 0 -20"
  printf '%s\n' "3 0 2 4" "3 2 1 4" "3 1 3 4" "3 3 0 4" "3 2 0 5" "3 1 2 5" "3 3 1 5" "3 0 3 5"
} > oct.off
ideal='"preop": {"mesh": "oct.off"}, "intraop": {"mesh": "oct.off", "probe_pose": [1, 2, 3, 10, 20, 30]}'
printf '%s\n' "{ $ideal, \"init\": [1.5, 2, 3, 12, 20, 30], \"truth\": [1, 2, 3, 10, 20, 30] }" > ok.json
# US1 (the plane x = 0 of the probe) 24 mm beside the octahedron's centre misses it; US0 and US2 cut it.
printf '%s\n' "{ $ideal, \"init\": [25, 2, 3, 10, 20, 30], \"truth\": [1, 2, 3, 10, 20, 30] }" > missing_start.json
printf '{ "preop": ' > broken.json

"$usvs" register missing_start.json --json > missing.out 2> missing.err
status=$?
[ "$status" -le 1 ] || fail "register from a start that misses: exit $status, expected 0 or 1: $(cat missing.err)"
grep -q '"start_missed": "US1"' missing.out || fail "register from a start that misses: no start_missed in the JSON"
grep -q 'misses the preoperative object' missing.err || fail "register from a start that misses: nothing said on stderr"

"$usvs" table ok.json broken.json ok.json --methods vvs-full,icp > table.out 2> table.err
status=$?
[ "$status" = 1 ] || fail "table with a broken case: exit $status, expected 1"
grep -q 'failed' table.out || fail "table with a broken case: not marked in the table"
[ "$(grep -c '^vvs-full: final error' table.out)" = 1 ] || fail "table with a broken case: no summary for vvs-full"
grep -q '2/3 converged, 1 failed' table.out || fail "table with a broken case: counts wrong: $(grep 'final error' table.out)"
grep -q "case 'broken.json' failed" table.err || fail "table with a broken case: not said on stderr"

if [ "$failures" -gt 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all register/table checks passed"
