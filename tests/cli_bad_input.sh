#!/usr/bin/env bash
# The CLI contract for bad input (docs/cli.md): exit status exactly 2, exactly one non-empty line on
# stderr, nothing on stdout; and --version / --help exit 0.
# Usage: cli_bad_input.sh USVS_BINARY SCRATCH_DIR
set -u
usvs=${1:?usage: cli_bad_input.sh USVS_BINARY SCRATCH_DIR}
dir=${2:?usage: cli_bad_input.sh USVS_BINARY SCRATCH_DIR}
case $usvs in /*) ;; *) usvs=$PWD/$usvs ;; esac
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)  # the cases run from inside $dir
rm -rf "$dir"
mkdir -p "$dir"
cd "$dir" || exit 1

# A closed octahedron |x| + |y| + |z| <= 20 (faces counter-clockwise seen from outside) and the
# same with one face missing.
write_octahedron() {  # $1 file, $2 number of faces to write (8: closed)
  {
    echo "OFF"
    echo "6 $2 0"
    printf '%s\n' "20 0 0" "-20 0 0" "0 20 0" "0 -20 0" "0 0 20" "0 0 -20"
    printf '%s\n' "3 0 2 4" "3 2 1 4" "3 1 3 4" "3 3 0 4" "3 2 0 5" "3 1 2 5" "3 3 1 5" "3 0 3 5" | head -n "$2"
  } > "$1"
}
write_octahedron oct.off 8
write_octahedron open.off 7
: > empty.off
# Garbage: a fixed byte pattern, binary, no valid header for any format.
for _ in $(seq 1 300); do printf '\001\376\177\200\033garbage\377\000'; done > garbage.stl

failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# Each usvs start costs 0.15-0.3 s of CPU (it loads ~140 shared libraries), so the cases are
# few and run in parallel: `bad NAME ARGS...` and `good NAME ARGS...` start usvs in the
# background, keeping its status, stdout and stderr; the checks come after `wait`.
bad_cases=()
good_cases=()
start() {
  local name=$1
  shift
  { "$usvs" "$@" > "$name.out" 2> "$name.err"; echo $? > "$name.status"; } &
  echo "usvs $*" > "$name.cmd"
}
bad() {
  bad_cases+=("$1")
  start "$@"
}
good() {
  good_cases+=("$1")
  start "$@"
}

# Status 2, stdout empty, stderr exactly one non-empty line.
check_bad() {
  local name=$1 status lines before=$failures
  status=$(cat "$name.status")
  [ "$status" = 2 ] || fail "$name: exit status $status, expected 2 ($(cat "$name.cmd"))"
  [ -s "$name.out" ] && fail "$name: stdout not empty: $(head -c 200 "$name.out")"
  lines=$(wc -l < "$name.err")
  # One line: one newline, at the very end, and something other than blanks before it.
  if [ "$lines" != 1 ] || [ -n "$(tail -c 1 "$name.err")" ] || ! grep -q '[^[:space:]]' "$name.err"; then
    fail "$name: stderr is not exactly one non-empty line ($lines lines): $(cat "$name.err")"
  fi
  [ "$failures" = "$before" ] && echo "ok   $name: $(cat "$name.err")"
}

check_good() {
  local name=$1 status before=$failures
  status=$(cat "$name.status")
  [ "$status" = 0 ] || fail "$name: exit status $status, expected 0 ($(cat "$name.cmd")): $(cat "$name.err")"
  [ -s "$name.out" ] || fail "$name: nothing on stdout"
  [ "$failures" = "$before" ] && echo "ok   $name"
}

good_pose=--pose=1,2,3,10,20,30

# Good cases too, so that a bad-input pass is not a broken binary or mesh.
good version --version
good help features --help
good features_ok features --mesh oct.off "$good_pose" --json

# usvs features: bad files.
bad missing_file features --mesh no_such_file.off "$good_pose"
bad garbage_stl features --mesh garbage.stl "$good_pose"
bad empty_file features --mesh empty.off "$good_pose"
bad open_mesh features --mesh open.off "$good_pose"
# usvs features: bad fields of view (docs/cli.md).
bad fov_kind features --mesh oct.off "$good_pose" --fov circle:0,0,1
bad fov_short features --mesh oct.off "$good_pose" --fov rect:0,1,2
bad fov_order features --mesh oct.off "$good_pose" --fov rect:5,1,0,10
bad fov_nan features --mesh oct.off "$good_pose" --fov-us1 rect:0,1,0,nan
bad fov_angle features --mesh oct.off "$good_pose" --fov-us2 fan:0,0,120,10,50
bad fov_radii features --mesh oct.off "$good_pose" --fov fan:0,-10,30,50,20
bad fov_outside features --mesh oct.off "$good_pose" --fov rect:100,200,100,200
good fov_ok features --mesh oct.off "$good_pose" --fov fan:0,-30,30,20,60 --fov-us0 rect:-10,10,-10,10 --json
# usvs features: bad poses.
bad nan_pose features --mesh oct.off --pose=1,2,3,nan,0,0
bad short_pose features --mesh oct.off --pose=1,2,3
bad not_rigid features --mesh oct.off --pose=2,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1
bad pose_misses features --mesh oct.off --pose=1000,0,0,0,0,0
# usvs features: bad usage.
bad no_mesh features "$good_pose"
bad bad_probe features --mesh oct.off "$good_pose" --probe=triple
bad unknown_flag features --mesh oct.off "$good_pose" --frobnicate
bad no_subcommand

# usvs servo: bad arguments.
goal=--goal=0.5,-0.5,0.3,2,-3,4
start=--start=0,0,0,0,0,0
bad servo_negative_gain servo --mesh oct.off "$start" "$goal" --gain=-1
bad servo_bad_matrix servo --mesh oct.off "$start" "$goal" --matrix=bogus
bad servo_bad_iter servo --mesh oct.off "$start" "$goal" --max-iter=abc
bad servo_no_goal servo --mesh oct.off "$start"
bad servo_nan_start servo --mesh oct.off --start=0,0,nan,0,0,0 "$goal"
bad servo_goal_misses servo --mesh oct.off "$start" --goal=0,0,-500,0,0,0
bad servo_open_mesh servo --mesh open.off "$start" "$goal"
bad servo_negative_search servo --mesh oct.off "$start" "$goal" --search=-5

# usvs register: bad case files (docs/cli.md's format).
case_with() {  # $1 file, $2 the case's JSON
  printf '%s\n' "$2" > "$1"
}
ideal='"preop": {"mesh": "oct.off"}, "intraop": {"mesh": "oct.off", "probe_pose": [1, 2, 3, 10, 20, 30]}'
case_with case_ok.json "{ $ideal, \"init\": [1.5, 2, 3, 12, 20, 30] }"
case_with case_no_init.json "{ $ideal }"
case_with case_bad_type.json "{ $ideal, \"init\": \"abc\" }"
case_with case_short_pose.json "{ $ideal, \"init\": [1, 2] }"
case_with case_no_preop_file.json '{ "preop": {"mesh": "nowhere.off"}, "intraop": {"mesh": "oct.off", "probe_pose": [0,0,0,0,0,0]}, "init": [0,0,0,0,0,0] }'
case_with case_open_preop.json '{ "preop": {"mesh": "open.off"}, "intraop": {"mesh": "oct.off", "probe_pose": [0,0,0,0,0,0]}, "init": [0,0,0,0,0,0] }'
case_with case_no_volume_file.json '{ "preop": {"volume": "nowhere.mha", "iso": 1}, "intraop": {"mesh": "oct.off", "probe_pose": [0,0,0,0,0,0]}, "init": [0,0,0,0,0,0] }'
case_with case_no_image_file.json '{ "preop": {"mesh": "oct.off"}, "intraop": {"images": [{"plane": "US0", "file": "a.png", "spacing": [0.3, 0.3], "origin": [0, 0]}, {"plane": "US1", "file": "b.png", "spacing": [0.3, 0.3], "origin": [0, 0]}, {"plane": "US2", "file": "c.png", "spacing": [0.3, 0.3], "origin": [0, 0]}], "iso": 100}, "init": [0,0,0,0,0,0] }'
case_with case_intraop_misses.json '{ "preop": {"mesh": "oct.off"}, "intraop": {"mesh": "oct.off", "probe_pose": [500,0,0,0,0,0]}, "init": [0,0,0,0,0,0] }'
case_with case_pose_out_of_range.json "{ $ideal, \"init\": [1.5, 2, 3, 12, 20, 30], \"truth\": [1, 2, 3, 10, 20, 1e308] }"
printf '{ "preop": ' > case_not_json.json
bad register_missing_case register no_such_case.json
bad register_not_json register case_not_json.json
bad register_no_init register case_no_init.json
bad register_bad_type register case_bad_type.json
bad register_short_pose register case_short_pose.json
bad register_no_preop_file register case_no_preop_file.json
bad register_open_preop register case_open_preop.json
bad register_no_volume_file register case_no_volume_file.json
bad register_no_image_file register case_no_image_file.json
bad register_intraop_misses register case_intraop_misses.json
bad register_pose_out_of_range register case_pose_out_of_range.json
bad register_bad_method register case_ok.json --method=bogus
bad study_bad_method study --mesh oct.off --methods=bogus
bad study_open_mesh study --mesh open.off
bad study_negative_restarts study --mesh oct.off --restarts=-1

# Malformed mesh and volume files kept as regression cases (docs/bad-inputs.md), each named by
# its fault: meshes through `usvs features`, volumes through `usvs mesh`.
data=$here/data/bad-inputs
for f in "$data"/*; do
  name=file_$(basename "$f" | tr '.' '_')
  case $f in
    *.ply|*.stl|*.obj|*.off) bad "$name" features --mesh "$f" "$good_pose" --json ;;
    *) bad "$name" mesh --volume "$f" --iso 70 --out "$name.ply" ;;
  esac
done
bad pose_dev_zero features --mesh oct.off --pose=/dev/zero
bad pose_directory features --mesh oct.off --pose=.
# usvs track: bad motions, rates, latencies, gains (docs/cli.md).
track=(track --mesh oct.off --view=1,2,3,10,20,30 --duration=6)
bad track_unknown_motion "${track[@]}" --motion=wobble:1,2
bad track_short_spec "${track[@]}" --motion=breathing:10,4
bad track_bad_n "${track[@]}" --motion=breathing:10,4,1.5
bad track_nan_amp "${track[@]}" --motion=sine:nan,2
bad track_zero_axis "${track[@]}" --motion=ramp:1,0,0,0
bad track_no_file "${track[@]}" --motion=file:nowhere.csv
bad track_zero_rate "${track[@]}" --motion=breathing:10,4,1 --rate=0
bad track_bad_latency "${track[@]}" --motion=breathing:10,4,1 --latency=-1
bad track_unstable_gain "${track[@]}" --motion=breathing:10,4,1 --gain=100
bad track_bad_controller "${track[@]}" --motion=breathing:10,4,1 --controller=bogus
bad track_view_misses track --mesh oct.off --view=0,0,500,0,0,0 --motion=breathing:10,4,1
# A motion that takes the object out of the planes: reported, exit 1.
start track_lost "${track[@]}" --motion=ramp:40 --controller=proportional --gain=1 --json

wait
[ "$(cat track_lost.status)" = 1 ] || fail "track_lost: exit status $(cat track_lost.status), expected 1"
grep -q '"lost_frames": [1-9]' track_lost.out || fail "track_lost: no lost frames reported: $(head -c 300 track_lost.out)"
for name in "${good_cases[@]}"; do check_good "$name"; done
grep -q '[0-9]\+\.[0-9]\+' version.out || fail "version: no version number in: $(cat version.out)"
grep -q -- '--mesh' help.out || fail "help: --mesh not described"
grep -q -- '--pose' help.out || fail "help: --pose not described"
head -c 1 features_ok.out | grep -q '{' || fail "features_ok: stdout is not a JSON document"
for name in "${bad_cases[@]}"; do check_bad "$name"; done
# The faults some files are named for, said: a refusal for another reason would hide a gap (the
# DICOM one once ended in exit 2 too, after allocating 4 GB and 20 s).
said() { grep -q -- "$2" "$1.err" || fail "$1: the error does not say '$2': $(cat "$1.err")"; }
said file_dicom_pixel_data_past_end "(7FE0,0010) of 4026531840 bytes that runs past the end"
said file_inr_extra_data_inr "more data than the header declares"
said file_inr_garbled_field_inr "unknown header field"
said file_mha_unknown_field_mha "unknown header field"
said file_mha_dimsize_short_mha "DimSize needs 3 numbers"
said file_nii_zero_voxel_size_nii "pixdim\[1\] is 0"
said file_nii_fractional_vox_offset_nii "vox_offset 352.5"
said file_nrrd_ascii_extra_values_nrrd "69 values, the header declares 64"
said file_obj_normal_index_missing_obj "normal that is not there"
said file_off_face_extra_numbers_off "face 3 has 3 colour numbers"
said file_off_negative_edge_count_off "bad counts line"
said file_off_vertex_extra_numbers_off "vertex 2 has 5 numbers"
said file_ply_bad_version_ply "version 1.0 expected"
said file_ply_int_coordinate_ply "vertex property y is not a float or double"
said file_nii_nan_sform_nii "the sform holds a value that is not finite"
[ "${#bad_cases[@]}" -ge 35 ] || fail "only ${#bad_cases[@]} bad-input cases ran"

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "all CLI bad-input checks passed (${#bad_cases[@]} bad inputs)"
