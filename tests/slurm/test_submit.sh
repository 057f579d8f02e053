#!/bin/bash
# slurm/submit's argument checks, against a fake sbatch (no Slurm needed): each mistake gives
# exit 2 and exactly one line "submit: ..." on stderr, and submits nothing; an ensemble with a
# mistake is caught by `fallens plan` before sbatch is called; paths with spaces reach sbatch
# as single arguments.
#   bash tests/slurm/test_submit.sh FALLENS_BINARY SUBMIT      (ctest -L integration)
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 FALLENS_BINARY SUBMIT" >&2; exit 2; }
FALLENS_BIN=$(realpath -- "$1")
SUBMIT=$(realpath -- "$2")
W=$(mktemp -d "/tmp/fallens submit test.XXXXXX")   # a space in every path
trap 'rm -rf "$W"' EXIT
cd "$W"
mkdir bin
cat > bin/sbatch <<'SB'
#!/bin/bash
# fake sbatch: one argument per line into sbatch.log, prints a job id
n=$(( $(cat sbatch.n 2>/dev/null || echo 100) + 1 )); echo "$n" > sbatch.n
{ echo "--- job $n"; printf '%s\n' "$@"; } >> sbatch.log
echo "$n"
SB
chmod +x bin/sbatch
export PATH=$W/bin:$PATH FALLENS=$FALLENS_BIN
failed=0
fail() { echo "FAIL: $*"; failed=1; }
# error MESSAGE -- ARGS...: exit 2, stderr exactly "submit: MESSAGE", nothing submitted
error() {
  local msg=$1; shift 2
  rm -f sbatch.log
  set +e
  "$SUBMIT" "$@" >out.txt 2>err.txt
  local got=$?
  set -e
  [ "$got" -eq 2 ] || { fail "submit $*: exit $got, expected 2: $(cat out.txt err.txt)"; return; }
  [ "$(cat err.txt)" = "submit: $msg" ] || { fail "submit $*: stderr
  '$(cat err.txt)', expected
  'submit: $msg'"; return; }
  [ ! -s out.txt ] || { fail "submit $*: wrote to stdout: $(cat out.txt)"; return; }
  [ ! -e sbatch.log ] || { fail "submit $*: called sbatch: $(cat sbatch.log)"; return; }
  echo "ok: submit $* -> 2: $msg"
}
mkdir "my study"
cat > "my study/tiny ens.yaml" <<'YAML'
name: tiny
scene:
  particles: {count: 60}
  width_d: 6.06
  protocol: {t_relax: 0.005, t_end: 0.01}
seeds: {count: 2}
YAML
printf 'name: bad\nscene_file: [x\n' > "my study/bad.yaml"
printf 'name: bad\nscene_file: nothere.yaml\nseeds: {count: 2}\n' > "my study/nofile.yaml"
ens="my study/tiny ens.yaml"
error "need ENSEMBLE.yaml and OUTPUT.h5 (see --help)" --
error "need ENSEMBLE.yaml and OUTPUT.h5 (see --help)" -- "$ens"
error "--array needs a number" -- --array
error "--array needs a number" -- --array= "$ens" out.h5
error "--array wants a positive number of tasks, not '0'" -- --array 0 "$ens" out.h5
error "unknown option --frob (sbatch options go after OUTPUT.h5; see --help)" -- --frob "$ens" out.h5
error "no readable ensemble file 'missing.yaml'" -- missing.yaml out.h5
error "my study/bad.yaml:3: syntax: end of sequence flow not found (nothing submitted)" -- "my study/bad.yaml" out.h5
error "my study/nofile.yaml:2: scene_file: cannot open scene file 'my study/nothere.yaml': No such file or directory (nothing submitted)" -- "my study/nofile.yaml" out.h5
error "output 'my study' is a directory: name the .h5 file to write" -- "$ens" "my study"
touch afile
error "cannot create the output directory '$W/afile/sub'" -- "$ens" afile/sub/out.h5
FALLENS=/nonexistent/fallens error "fallens binary '/nonexistent/fallens' not found (PATH or FALLENS=): needed to check '$ens'" -- "$ens" out.h5
"$SUBMIT" --help | grep -q "^usage: slurm/submit" || fail "--help prints no usage"

# A good submission with spaces in the paths: each path is one argument of sbatch.
rm -f sbatch.log
out=$("$SUBMIT" --array 2 "$ens" "my results/out put.h5" -n 2)
[ "$out" = "array 101 fallens-array.sbatch: 2 shards -> $W/my results/out put.shards/shard-{0..1}.h5
merge 102 fallens-merge.sbatch: after array 101 -> $W/my results/out put.h5" ] || fail "submit --array said: $out"
grep -qxF "$W/my study/tiny ens.yaml" sbatch.log || fail "the ensemble path reached sbatch split: $(cat sbatch.log)"
grep -qxF "$W/my results/out put.shards" sbatch.log || fail "the shard directory reached sbatch split: $(cat sbatch.log)"
grep -qxF "$W/my results/out put.h5" sbatch.log || fail "the output path reached sbatch split: $(cat sbatch.log)"
[ -d "my results" ] || fail "the output directory was not created"

# A fallens that cannot run here (a library only the jobs' MODULES provide): warned, submitted.
printf '#!/bin/bash\necho "fallens: error while loading shared libraries: libhdf5_serial.so.103" >&2\nexit 127\n' > bin/fallens-nolib
chmod +x bin/fallens-nolib
rm -f sbatch.log
out=$(FALLENS=$W/bin/fallens-nolib "$SUBMIT" "$ens" out.h5 2>err.txt) || fail "submit with an unrunnable fallens failed: $(cat err.txt)"
[ "$(cat err.txt)" = "submit: warning: '$W/bin/fallens-nolib plan' could not run here (exit 127: fallens: error while loading shared libraries: libhdf5_serial.so.103): '$ens' not checked" ] \
  || fail "unrunnable fallens: stderr '$(cat err.txt)'"
[ "$out" = "single 103 fallens.sbatch: $W/$ens -> $W/out.h5" ] || fail "unrunnable fallens: submit said '$out'"
# Not found here but MODULES set (the jobs load it): warned, submitted.
rm -f sbatch.log
out=$(MODULES=fallens FALLENS=/nonexistent/fallens "$SUBMIT" "$ens" out.h5 2>err.txt) || fail "submit with MODULES failed: $(cat err.txt)"
[ "$(cat err.txt)" = "submit: warning: '/nonexistent/fallens' not found here (MODULES=fallens is loaded only in the jobs): '$ens' not checked" ] \
  || fail "MODULES: stderr '$(cat err.txt)'"
[ -s sbatch.log ] || fail "MODULES: nothing submitted"
[ "$failed" = 0 ] || exit 1
echo "ok: submit --array 2 with spaces in the paths; unrunnable fallens warned"
echo "ALL OK"
