#!/usr/bin/env bash
# Faults at run time (docs/cli.md "Output files and interruptions"): an output folder that
# cannot be written, a full disk, a write refused part way, and SIGINT during `usvs study` and
# `usvs mesh`. Each ends with exit status 2 (130 for SIGINT) and one "usvs: error:" line naming
# the file and the reason, after any progress lines; nothing half-written is left: no file
# under the output name unless whole (an older file stays as it was), no temporary.
# The read-only and the full file systems are tmpfs mounts in a private mount namespace
# (unshare -m: root, as in CI); without it those cases are reported as not run, and the
# others (a path through a file, RLIMIT_FSIZE) still run.
# Usage: cli_output_faults.sh USVS_BINARY SOURCE_DIR SCRATCH_DIR
set -u
usvs=${1:?usage: cli_output_faults.sh USVS_BINARY SOURCE_DIR SCRATCH_DIR}
src=${2:?usage}
dir=${3:?usage}
rm -rf "$dir"
mkdir -p "$dir"
cd "$dir" || exit 1
egg=$src/meshes/egg.ply
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# check NAME STATUS_EXPECTED PATTERN FOLDER...: the status, exactly one "usvs: error:" line, the last
# line of stderr, matching PATTERN; no temporary (.tmp-*) in the folders.
check() {
  local name=$1 want=$2 pattern=$3 status errors last before=$failures
  shift 3
  status=$(cat "$name.status")
  [ "$status" = "$want" ] || fail "$name: exit status $status, expected $want: $(tail -n 3 "$name.err")"
  errors=$(grep -c '^usvs: error: ' "$name.err")
  [ "$errors" = 1 ] || fail "$name: $errors 'usvs: error:' lines: $(cat "$name.err")"
  grep -q 'internal error' "$name.err" && fail "$name: internal error: $(cat "$name.err")"
  last=$(tail -n 1 "$name.err")
  case $last in usvs:\ error:\ *) ;; *) fail "$name: the last line of stderr is not the error: $last" ;; esac
  echo "$last" | grep -Eq "$pattern" || fail "$name: the error does not say '$pattern': $last"
  local d
  for d in "$@"; do
    if [ -n "$(find "$d" -name '.tmp-*' -o -name '*.tmp' 2>/dev/null)" ]; then
      fail "$name: temporaries left: $(find "$d" -name '.tmp-*' -o -name '*.tmp')"
    fi
  done
  [ "$failures" = "$before" ] && echo "ok   $name: $last"
}
run() {  # run NAME ARGS...: usvs ARGS, status in NAME.status
  local name=$1
  shift
  "$usvs" "$@" > "$name.out" 2> "$name.err"
  echo $? > "$name.status"
}

# A path through a regular file (ENOTDIR): fails for root too.
echo "a file" > file
run through_file phantom --kind egg --out file/egg.ply
check through_file 2 "cannot write 'file/egg.ply': Not a directory" .
run through_file_report servo --mesh "$egg" --start=0,0,0,0,0,0 --goal=1,0,0,0,0,0 --out file/report
check through_file_report 2 "cannot write 'file/report': Not a directory" .

# A write refused part way by the file-size limit (EFBIG, as a full disk would refuse): an older
# file of the same name stays whole.
mkdir -p limited
echo "older" > limited/egg.ply
(trap '' XFSZ; ulimit -f 2; "$usvs" phantom --kind egg --out limited/egg.ply > fsize.out 2> fsize.err; echo $? > fsize.status)
check fsize 2 "cannot write 'limited/egg.ply': File too large" limited
[ "$(cat limited/egg.ply)" = older ] || fail "fsize: the older limited/egg.ply was changed"
(trap '' XFSZ; ulimit -f 2; "$usvs" servo --mesh "$egg" --start=0,0,0,0,0,0 --goal=1,0,0,0,0,0 --out limited/report > fsize_report.out 2> fsize_report.err; echo $? > fsize_report.status)
check fsize_report 2 "cannot write 'limited/report/[a-zA-Z0-9_]+\.(png|csv)': File too large" limited

# SIGINT while study runs its trials (job control: a background job that does not ignore
# SIGINT), once its progress bar shows: 130, nothing in the output folder.
set -m
"$usvs" study --mesh "$egg" --n 2000 --methods vvs-full --out interrupted > sigint.out 2> sigint.err &
pid=$!
for _ in $(seq 1 600); do grep -q 'study \[' sigint.err 2>/dev/null && break; sleep 0.1; done
kill -INT "$pid"
wait "$pid"
echo $? > sigint.status
set +m
check sigint 130 "interrupted \(SIGINT\)" .
[ -e interrupted/study.csv ] && fail "sigint: interrupted/study.csv written"

# The read-only folder and the full disk: tmpfs mounts in a private mount namespace.
if unshare -m true 2> /dev/null; then
  # One 4 KiB file system per case: a study.csv of 4 runs fits, nothing else does.
  mkdir -p ro full_ply full_off full_report full_study full_mesh full_mha full_nii full_mhd
  unshare -m bash -c '
    mount -t tmpfs -o ro,size=64k tmpfs ro || exit 9
    for d in full_*; do mount -t tmpfs -o size=4k tmpfs $d || exit 9; done
    run() { local name=$1; shift; "$0" "$@" > "$name.out" 2> "$name.err"; echo $? > "$name.status"; }
    run ro_mesh phantom --kind egg --out ro/egg.ply
    run ro_report servo --mesh "$1" --start=0,0,0,0,0,0 --goal=1,0,0,0,0,0 --out ro/report
    run full_ply phantom --kind egg --out full_ply/egg.ply
    run full_off phantom --kind egg --out full_off/egg.off
    run full_report servo --mesh "$1" --start=0,0,0,0,0,0 --goal=1,0,0,0,0,0 --out full_report/report
    run full_study study --mesh "$1" --n 4 --methods vvs-full --out full_study/study
    run full_mesh mesh --volume "$2" --iso 70 --facet-size 3 --out full_mesh/organ.ply
    run full_mha phantom --volume ct --out full_mha/ct.mha
    run full_nii phantom --volume ct --out full_nii/ct.nii
    run full_mhd phantom --volume ct --out full_mhd/ct.mhd
    ls -A full_ply full_off full_mesh full_mha full_nii full_mhd > full.list
    find full_* -name ".tmp-*" -o -name "*.tmp" > full.temps
  ' "$usvs" "$egg" "$src/volumes/egg_ct.mha"
  [ $? = 9 ] && fail "tmpfs mounts failed"
  check ro_mesh 2 "cannot write 'ro/egg.ply': Read-only file system" .
  check ro_report 2 "cannot write 'ro/report': Read-only file system" .
  check full_ply 2 "cannot write 'full_ply/egg.ply': No space left on device" .
  check full_off 2 "cannot write 'full_off/egg.off': No space left on device" .
  check full_report 2 "cannot write 'full_report/report/[a-zA-Z0-9_]+\.(png|csv)': No space left on device" .
  check full_study 2 "cannot write 'full_study/study/success.png': No space left on device" .
  check full_mesh 2 "cannot write 'full_mesh/organ.ply': No space left on device" .
  check full_mha 2 "cannot write 'full_mha/ct.mha': No space left on device" .
  check full_nii 2 "cannot write 'full_nii/ct.nii': No space left on device" .
  check full_mhd 2 "cannot write 'full_mhd/ct.mhd': No space left on device" .
  [ -s full.temps ] && fail "full: temporaries left: $(cat full.temps)"
  grep -Eq '\.(ply|off|mha|nii|mhd|raw)$' full.list && fail "full: a mesh or volume written on a full disk: $(cat full.list)"
else
  echo "not run: read-only and full file systems (unshare -m needs root)"
fi

echo "$failures failed"
[ "$failures" = 0 ]
