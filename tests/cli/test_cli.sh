#!/usr/bin/env bash
# `fallens run` and `fallens plan` from the outside: each bad-input class gives its exact message
# and exit code 2 (command-line mistakes too, not CLI11's own codes); a small scene runs, prints
# its summary and writes a valid file; tools/compare_runs.py finds two runs of one seed equal and
# of two seeds different; SIGINT/SIGTERM end a run with its file written and exit 130/143.
# Usage: test_cli.sh FALLENS PYTHON COMPARE_RUNS_PY MPI_THREAD_SINGLE_SO
set -euo pipefail
FALLENS=$(readlink -f "$1")
PY=$2
COMPARE=$(readlink -f "$3")
THREAD_SINGLE=$(readlink -f "$4")
W=$(mktemp -d /tmp/fallens-cli-test.XXXXXX)
trap 'rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL: $*"; exit 1; }
# wait_exit PID: waits for the background job PID and sets `got` to its exit status.
wait_exit() { set +e; wait "$1"; got=$?; set -e; }
# expect_ignored_sigint PID WHAT OUTPUT: SIGINT leaves the job running; SIGTERM then ends it
# with exit 143.
expect_ignored_sigint() {
  kill -s INT "$1"
  sleep 0.5
  kill -0 "$1" 2>/dev/null || fail "$2 started with SIGINT ignored ended on SIGINT: $(cat "$3")"
  kill -s TERM "$1"
  wait_exit "$1"
  [ "$got" -eq 143 ] || fail "$2 started with SIGINT ignored: SIGTERM gave exit $got, expected 143: $(cat "$3")"
}
# expect CODE "TEXT" -- command...
#   CODE 2 with TEXT not "Usage": bad input. stdout must be empty and stderr's first line must be
#     exactly "fallens: TEXT"; a second line, if any, only the --help hint of command-line
#     mistakes ("Run 'fallens run --help' for the options.").
#   otherwise: the exit code, and TEXT a substring of stdout + stderr.
expect() {
  local code=$1 msg=$2; shift 3
  set +e
  "$@" >out.txt 2>err.txt
  got=$?
  set -e
  out=$(cat out.txt err.txt)
  [ "$got" -eq "$code" ] || fail "$*: exit $got, expected $code: $out"
  if [ "$code" -eq 2 ] && [ "$msg" != Usage ]; then
    [ ! -s out.txt ] || fail "$*: bad input wrote to stdout: $(cat out.txt)"
    local first
    first=$(head -n 1 err.txt)
    [ "$first" = "fallens: $msg" ] || fail "$*: stderr line 1 is
  '$first', expected
  'fallens: $msg'"
    if [ "$(wc -l <err.txt)" -gt 1 ]; then
      [ "$(wc -l <err.txt)" -eq 2 ] || fail "$*: more than two lines on stderr: $(cat err.txt)"
      grep -qxE "Run 'fallens( [a-z]+| ENSEMBLE\.yaml)? --help' for the (options|usage)\." <<<"$(tail -n 1 err.txt)" \
        || fail "$*: second stderr line is not the --help hint: $(tail -n 1 err.txt)"
    fi
  else
    [[ "$out" == *"$msg"* ]] || fail "$*: message '$out' lacks '$msg'"
  fi
  echo "ok: $* -> $code"
}
printf 'contacts:\n  eps: 1.2\n' > eps.yaml
printf 'protocol:\n  lattice_spacing_d: 0.9\n' > overlap.yaml
printf 'width_d: 0.5\n' > narrow.yaml
printf 'contacts:\n  epsilon: 0.9\n' > unknown.yaml
printf 'contacts: [1, 2\n' > syntax.yaml
printf 'walls:\n  strips:\n    - {y_s_d: 500, width_d: 2, mu_w: 3}\n' > strip.yaml
printf 'particles: {count: 60}\nwidth_d: 6.06\nprotocol: {t_relax: 0.005, t_end: 0.01}\nmeasure: {top: {}, energy: {}}\n' > small.yaml
expect 2 "eps.yaml:2: contacts.eps: must be in [0, 1], got 1.2" -- "$FALLENS" run eps.yaml
expect 2 "overlap.yaml:2: protocol.lattice_spacing_d: must be >= 1 (closer lattice sites would overlap), got 0.9" -- "$FALLENS" run overlap.yaml
expect 2 "narrow.yaml:1: width_d: must be > 1 (the container must be wider than a particle), got 0.5" -- "$FALLENS" run narrow.yaml
expect 2 "unknown.yaml:2: contacts.epsilon: unknown key; allowed keys: eps, mu, beta0, eps_w, mu_w, beta0w" -- "$FALLENS" run unknown.yaml
expect 2 "syntax.yaml:2: syntax: end of sequence flow not found" -- "$FALLENS" run syntax.yaml
expect 2 "strip.yaml:3: walls.strips[0]: must lie within the walls' span [-36.7, 80.06] d (free fall below the piston top to h0 + 10 d), got [499, 501) d" -- "$FALLENS" run strip.yaml
expect 2 "missing.yaml: cannot open scene file 'missing.yaml': No such file or directory" -- "$FALLENS" run missing.yaml
# A device or a data file is not read until memory runs out (it ended in "std::bad_alloc").
expect 2 "/dev/zero: cannot read scene file '/dev/zero': longer than 16 MB, which no configuration is (is it the right file?)" -- "$FALLENS" run /dev/zero
expect 2 "cannot write output '/nonexistent-dir/x.h5': directory '/nonexistent-dir' does not exist" -- "$FALLENS" run small.yaml -o /nonexistent-dir/x.h5
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o small.h5 --seed 4
printf 'particles: {count: 60}\nwidth_d: 6.06\nprotocol: {t_relax: 0.005, t_end: 0.01}\nmeasure: {top: {}}\n' > no-energy.yaml
expect 0 "energy residual not measured (the scene's measure block has no energy)" -- "$FALLENS" run no-energy.yaml -o no-energy.h5
# A run stopped in the relaxation says so, not that its scene left the energy out (exit 3).
printf 'particles: {count: 60}\nprotocol: {t_relax: 0.005, t_end: 0.01}\nstability: {max_events: 200}\nmeasure: all\n' > limit.yaml
expect 3 "energy residual not measured (the run stopped at t = -0.00" -- "$FALLENS" run limit.yaml -o limit.h5 -q
grep -q "^v_rms(t=0)      not reached (the run stopped at t = -0.00" out.txt || fail "limit.yaml: $(cat out.txt)"
h5dump -H small.h5 >/dev/null || fail "small.h5 unreadable"
ls small.h5.partial-* 2>/dev/null && fail "a partial file was left behind"
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o again.h5 --seed 4 -q
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o other.h5 --seed 5 -q
expect 0 "identical: 1 runs" -- "$PY" "$COMPARE" small.h5 again.h5
expect 1 "run  /run@v_rms_t0  attribute " -- "$PY" "$COMPARE" small.h5 other.h5
# Ctrl-C / SIGTERM: the run stops within a few ms, still writes its file (status
# interrupted) and exits 130 / 143. An elastic gas on the piston for 5 s takes far longer than
# the second the signal waits.
printf 'contacts: {eps: 1, mu: 0, eps_w: 1, mu_w: 0}\nprotocol: {remove_piston: false, t_end: 5}\n' > long.yaml
# A script's background job starts with SIGINT ignored, and fallens keeps a signal it was told
# to ignore (a Ctrl-C meant for the script must not end it): only SIGTERM ends this one.
"$FALLENS" run long.yaml -o ignored.h5 -q >ignored.out 2>&1 &
pid=$!
sleep 1
expect_ignored_sigint "$pid" "a run" ignored.out
echo "ok: an ignored SIGINT stays ignored"
# The same for an ensemble run without mpirun: its rank 0 keeps the ignored SIGINT too.
printf 'scene_file: long.yaml\nseeds: [1]\n' > long-ens.yaml
"$FALLENS" long-ens.yaml -o ignored-ens.h5 >ignored-ens.out 2>&1 &
pid=$!
# The signal must come once rank 0 would have installed its handler (right after it stamps its
# checkpoint directory), or the test passes whatever that handler does.
for _ in $(seq 200); do [ -f ignored-ens.h5.d/fingerprint ] && break; sleep 0.05; done
[ -f ignored-ens.h5.d/fingerprint ] || fail "the ensemble did not start: $(cat ignored-ens.out)"
sleep 0.5
expect_ignored_sigint "$pid" "an ensemble" ignored-ens.out
echo "ok: an ensemble's ignored SIGINT stays ignored"
# Its checkpoint directory stays (a stamp, no run yet): the advice fits whose checkpoints they are.
[ -f ignored-ens.h5.d/fingerprint ] || fail "the stopped ensemble left no checkpoint directory"
expect 2 "'ignored-ens.h5.d' holds checkpoints of an unfinished ensemble: pass --resume to continue it, or remove the directory" -- "$FALLENS" long-ens.yaml -o ignored-ens.h5
sed 's/t_end: 5/t_end: 4/' long.yaml > long4.yaml
printf 'scene_file: long4.yaml\nseeds: [1]\n' > long4-ens.yaml
cp -r ignored-ens.h5.d edited.h5.d
for resume in "" --resume; do
  expect 2 "'edited.h5.d' holds checkpoints of a different ensemble (or of this one before it or its scene file changed); remove it or choose another output" -- "$FALLENS" long4-ens.yaml -o edited.h5 $resume
done
# Job control gives each background job its own process group, with SIGINT as it was.
set -m
for sig in INT:130 TERM:143; do
  "$FALLENS" run long.yaml -o "long-${sig%:*}.h5" >"long-${sig%:*}.out" 2>&1 &
  pid=$!
  sleep 1
  kill -s "${sig%:*}" "$pid"
  wait_exit "$pid"
  [ "$got" -eq "${sig#*:}" ] || fail "SIG${sig%:*}: exit $got, expected ${sig#*:}: $(cat "long-${sig%:*}.out")"
  grep -q "^status          interrupted: stopped on request at t = " "long-${sig%:*}.out" \
    || fail "SIG${sig%:*}: summary lacks the interrupted status: $(cat "long-${sig%:*}.out")"
  status=$(h5dump -a /run/status "long-${sig%:*}.h5")
  [[ "$status" == *'"interrupted"'* ]] || fail "SIG${sig%:*}: file lacks status interrupted"
  echo "ok: SIG${sig%:*} -> ${sig#*:}, file written"
done
# A second Ctrl-C ends the run at once; one that comes while the file is written removes the
# file's temporary name (it was left behind, a few ms after the first). The paper's scene is
# written in a few ms: the gaps below put the second signal before, in and after the write.
cp "$(dirname "$COMPARE")/../scenes/duran1996.yaml" paper.yaml
for gap in 0 0.001 0.002 0.003 0.004 0.005 0.006 0.008; do
  rm -f twice.h5 twice.h5.partial-*
  "$FALLENS" run paper.yaml -o twice.h5 -q >/dev/null 2>&1 &
  pid=$!
  sleep 0.15
  kill -INT "$pid"
  sleep "$gap"
  kill -INT "$pid" 2>/dev/null || true  # it may have ended already
  wait_exit "$pid"
  [ "$got" -eq 130 ] || fail "two SIGINTs $gap s apart: exit $got, expected 130"
  if ls twice.h5.partial-* >/dev/null 2>&1; then fail "two SIGINTs $gap s apart left $(ls twice.h5.partial-*)"; fi
  [ ! -e twice.h5 ] || h5dump -H twice.h5 >/dev/null || fail "two SIGINTs $gap s apart left a broken twice.h5"
done
# The same, the second signal sent once the temporary file holds data, so that it lands in the
# write (the output check before it creates and removes an empty file of that name). Looked for
# in a busy loop: the write takes a few ms. The old handler left the file here every time.
# written_partial PREFIX: true once PREFIX.partial-* exists and is not empty.
written_partial() {
  local parts
  parts=("$1".partial-*)
  [ -e "${parts[0]}" ] && [ -s "${parts[0]}" ]
}
rm -f twice.h5
"$FALLENS" run paper.yaml -o twice.h5 -q >/dev/null 2>&1 &
pid=$!
sleep 0.15
kill -INT "$pid"
seen=0
for ((i = 0; i < 200000; i++)); do  # not $(seq): it takes longer than the write
  if written_partial twice.h5; then seen=1; kill -INT "$pid"; break; fi
done
wait_exit "$pid"
[ "$got" -eq 130 ] || fail "a second SIGINT during the write: exit $got, expected 130"
if ls twice.h5.partial-* >/dev/null 2>&1; then fail "a second SIGINT during the write left $(ls twice.h5.partial-*)"; fi
[ "$seen" -eq 1 ] || fail "the run's temporary file was never seen with data: the test did not test"
echo "ok: a second SIGINT during the write leaves no partial file"
set +m
# A merge ended by SIGTERM while it writes takes its temporary file with it (it was left
# behind). 400 tiny runs take it long enough to write (0.3 s here) for the signal to land.
sed 's/count: 2000/count: 400/' "$(dirname "$COMPARE")/../bench/ensemble-tiny-2000.yaml" > many.yaml
for i in 0 1; do
  "$FALLENS" many.yaml --shard "$i/2" -o "many$i.h5" >/dev/null 2>&1 || fail "shard $i of many.yaml: exit $?"
done
"$FALLENS" merge many.h5 many0.h5 many1.h5 >/dev/null 2>&1 &
pid=$!
seen=0
for ((i = 0; i < 200000; i++)); do  # not $(seq): it takes longer than the write
  if written_partial many.h5; then seen=1; break; fi
done
kill -TERM "$pid"
wait_exit "$pid"
[ "$got" -eq 143 ] || fail "merge ended by SIGTERM: exit $got, expected 143"
if ls many.h5.partial-* >/dev/null 2>&1; then fail "merge ended by SIGTERM left $(ls many.h5.partial-*)"; fi
[ ! -e many.h5 ] || fail "merge ended by SIGTERM while writing left many.h5"
[ "$seen" -eq 1 ] || fail "the merge's temporary file was never seen with data: the test did not test"
echo "ok: a merge ended by SIGTERM leaves no partial file"
expect 0 "Usage" -- "$FALLENS" --help
expect 0 "fallens 0." -- "$FALLENS" --version
expect 2 "Usage" -- "$FALLENS"
expect 2 "The following argument was not expected: --frob" -- "$FALLENS" run small.yaml --frob
expect 2 "scene is required" -- "$FALLENS" run
expect 2 "ensemble is required" -- "$FALLENS" plan
expect 2 "unknown command 'rn' (commands: run, plan, merge, summary, or an ensemble YAML file)" -- "$FALLENS" rn small.yaml
expect 0 "Usage: fallens run" -- "$FALLENS" run --help
# Output and argument mistakes that used to pass: HDF5 over the input YAML, an empty -o, a seed
# beyond 64 bits, an ensemble given to run, run under mpirun, junk in --shard.
expect 2 "output small.yaml is the input file: choose another with -o" -- "$FALLENS" run small.yaml -o small.yaml
[ "$(head -n 1 small.yaml)" = "particles: {count: 60}" ] || fail "small.yaml was overwritten"
expect 2 "-o: the output file name is empty" -- "$FALLENS" run small.yaml -o ""
expect 2 "--seed: must be an integer in 0 .. 18446744073709551615, got 18446744073709551616" -- "$FALLENS" run small.yaml --seed 18446744073709551616
expect 2 "--seed: must be >= 0, got -1" -- "$FALLENS" run small.yaml --seed -1
printf 'scene_file: small.yaml\nseeds: {count: 2}\n' > ens.yaml
expect 2 "ens.yaml is an ensemble file (it names a base scene): run it with 'mpirun -n N fallens ens.yaml'" -- "$FALLENS" run ens.yaml
expect 2 "'fallens run' simulates one scene on one core, but mpirun started it 2 times: run it without mpirun, or put the scene in an ensemble file" -- env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 "$FALLENS" run small.yaml
set +e
env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=1 "$FALLENS" run small.yaml >rank1.txt 2>&1
got=$?
set -e
[ "$got" -eq 2 ] && [ ! -s rank1.txt ] || fail "rank 1 of 'mpirun fallens run': exit $got, said: $(cat rank1.txt)"
expect 2 "'fallens merge' is one process, but mpirun started it 2 times: run it without mpirun" -- env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 "$FALLENS" merge m.h5 small.h5
expect 2 "'fallens plan' is one process, but mpirun started it 2 times: run it without mpirun" -- env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 "$FALLENS" plan ens.yaml
expect 2 "'fallens summary' is one process, but mpirun started it 2 times: run it without mpirun" -- env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 "$FALLENS" summary m.h5
# A misspelt option is named, not the file argument it leaves missing.
expect 2 "The following argument was not expected: --verison" -- "$FALLENS" --verison
expect 2 "The following argument was not expected: --quiet=1" -- "$FALLENS" plan --quiet=1
# An MPI that grants no threads (MPI_THREAD_SINGLE) is refused before any run, not raced.
# (A sanitizer build wants its runtime first among the libraries: the shim comes before it.)
expect 2 "this MPI library gives thread level 0, below MPI_THREAD_FUNNELED (1), which fallens needs: rank 0 simulates in a thread beside its MPI loop" -- env LD_PRELOAD="$THREAD_SINGLE" ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0" "$FALLENS" ens.yaml -o single.h5
[ ! -e single.h5 ] && [ ! -e single.h5.d ] || fail "a refused MPI left output behind"
expect 2 "--shard: expected I/N with integers I and N, got '1/2/3'" -- "$FALLENS" ens.yaml --shard 1/2/3
expect 2 "--shard: expected I/N with integers I and N, got 'a/b'" -- "$FALLENS" ens.yaml --shard a/b
expect 2 "--shard: expected I/N with integers I and N, got ''" -- "$FALLENS" ens.yaml --shard ""
expect 2 "--shard: need 0 <= I < N, got '2/2'" -- "$FALLENS" ens.yaml --shard 2/2
expect 2 "output ens.yaml is the input file: choose another with -o" -- "$FALLENS" ens.yaml -o ens.yaml
expect 2 "output small.yaml is the ensemble's scene file: choose another with -o" -- "$FALLENS" ens.yaml -o small.yaml
# Named by the ensemble's output key, the advice says so (found by review: it said only -o).
printf 'scene_file: small.yaml\nseeds: {count: 2}\noutput: small.yaml\n' > ens-out.yaml
expect 2 "output small.yaml is the ensemble's scene file: choose another with the ensemble's output key, or with -o" -- "$FALLENS" ens-out.yaml
[ "$(head -n 1 small.yaml)" = "particles: {count: 60}" ] || fail "small.yaml was overwritten by the ensemble"
cp small.yaml scene.h5
expect 2 "output scene.h5 is the input file: choose another with -o" -- "$FALLENS" run scene.h5
expect 2 "small.h5 is not a fallens ensemble file: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml -o small.h5 --resume
h5dump -a /run/status small.h5 >/dev/null || fail "--resume onto a run file changed it"
expect 2 "--shard: expected I/N with integers I and N, got '-0/2'" -- "$FALLENS" ens.yaml --shard -0/2
# --resume continues this ensemble's file only: not another shard's, not one whose base scene
# file was edited since (the fingerprint covers every run's scene).
expect 0 "wrote sh.h5 (1 of 1 runs)" -- "$FALLENS" ens.yaml --shard 0/2 -o sh.h5
expect 2 "sh.h5 holds shard 0/2: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml --shard 1/2 -o sh.h5 --resume
expect 2 "sh.h5 holds shard 0/2: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml -o sh.h5 --resume
expect 0 "wrote e.h5 (2 of 2 runs)" -- "$FALLENS" ens.yaml -o e.h5
expect 0 "e.h5 is already complete (2 of 2 planned runs)" -- "$FALLENS" ens.yaml -o e.h5 --resume
expect 2 "e.h5 holds the whole ensemble, not shard 0/2: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml --shard 0/2 -o e.h5 --resume
echo "notes" > notes.h5
expect 2 "notes.h5 is not an HDF5 file: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml -o notes.h5 --resume
[ "$(cat notes.h5)" = "notes" ] || fail "--resume onto a text file changed it"
sed -i 's/count: 60/count: 61/' small.yaml
expect 2 "e.h5 holds a different ensemble: --resume would replace it; remove it or choose another output" -- "$FALLENS" ens.yaml -o e.h5 --resume
sed -i 's/count: 61/count: 60/' small.yaml
expect 2 "The following argument was not expected: --frob" -- "$FALLENS" ens.yaml --frob
# Outputs that the final rename would misuse or that would fail only after the run: a pipe
# (swapped for a regular file before), a name whose temporary "<name>.partial-<pid>" is too long.
mkfifo pipe.h5
expect 2 "cannot write output 'pipe.h5': it exists and is not a regular file" -- "$FALLENS" run small.yaml -o pipe.h5
[ -p pipe.h5 ] || fail "the pipe was replaced"
long=$(printf 'n%.0s' {1..245}).h5
expect 2 "cannot write output '$long': the name is too long for the file system (with the temporary suffix '.partial-<pid>')" -- "$FALLENS" run small.yaml -o "$long"
# The checkpoint directory OUT.h5.d: a plain file there, or a directory of other files, is named
# as such (both used to be reported as another ensemble's checkpoints); an empty one is used.
touch cp.h5.d
expect 2 "'cp.h5.d' is not a directory, but fallens keeps the runs of an unfinished ensemble there: remove it or choose another output" -- "$FALLENS" ens.yaml -o cp.h5
rm cp.h5.d && mkdir cp.h5.d && touch cp.h5.d/notes.txt
expect 2 "'cp.h5.d' holds files that are not an ensemble's checkpoints (it has no fingerprint): remove it or choose another output" -- "$FALLENS" ens.yaml -o cp.h5 --resume
rm cp.h5.d/notes.txt
expect 0 "wrote cp.h5 (2 of 2 runs)" -- "$FALLENS" ens.yaml -o cp.h5
[ ! -e cp.h5.d ] || fail "the checkpoint directory was left after a complete ensemble"
# fallens merge takes a run group's name as its index in the plan: a name that is not one is
# refused (it used to give "fallens: stoll", or, beyond the plan, count as a run).
expect 0 "wrote sh1.h5 (1 of 1 runs)" -- "$FALLENS" ens.yaml --shard 1/2 -o sh1.h5
for bad in 999999 x1; do
  cp sh1.h5 bad.h5
  "$PY" -c "import h5py, sys; f = h5py.File('bad.h5', 'a'); f.move('/runs/000001', '/runs/' + sys.argv[1])" "$bad"
  expect 2 "'bad.h5': /runs/$bad is not a run of its ensemble (runs are 000000 to 000001)" -- "$FALLENS" merge m.h5 sh.h5 bad.h5
done
# The output forgotten (`fallens merge s*.h5`): a shard, or an ensemble's output, is not replaced.
expect 2 "output 'sh.h5' is shard 0/2 of ensemble 'ens': merge would replace its runs; name a new file first: fallens merge OUT.h5 SHARD.h5..." -- "$FALLENS" merge sh.h5 sh1.h5
expect 0 "merged 2 shards into m2.h5" -- "$FALLENS" merge m2.h5 sh.h5 sh1.h5
expect 0 "merged 2 shards into m2.h5" -- "$FALLENS" merge m2.h5 sh.h5 sh1.h5  # an earlier merge is replaced
expect 2 "output 'e.h5' is the output of ensemble 'ens': merge would replace its runs; name a new file first: fallens merge OUT.h5 SHARD.h5..." -- "$FALLENS" merge e.h5 sh.h5 sh1.h5
# Nor a file that is not HDF5 (the ensemble file, named first by mistake); an empty file may go.
expect 2 "output 'ens.yaml' exists and is not an HDF5 file, as a merge's output would be: merge would replace it; name a new file first: fallens merge OUT.h5 SHARD.h5..." -- "$FALLENS" merge ens.yaml sh.h5 sh1.h5
grep -q "scene_file" ens.yaml || fail "merge changed the ensemble file"
: > empty.h5
expect 0 "merged 2 shards into empty.h5" -- "$FALLENS" merge empty.h5 sh.h5 sh1.h5
# A damaged file may be a shard with runs of its own: refused too, and left as it was.
cp sh.h5 damaged-shard.h5
"$PY" -c 'import sys; p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[len(b) // 2] ^= 0x10; open(p, "wb").write(b)' damaged-shard.h5
expect 2 "output 'damaged-shard.h5' is damaged (its bytes no longer match the CRC-32 seal fallens wrote at its end) and may be a shard's: merge would replace it; remove it first if it is not needed, or name a new file: fallens merge OUT.h5 SHARD.h5..." -- "$FALLENS" merge damaged-shard.h5 sh1.h5
cmp -s damaged-shard.h5 sh.h5 && fail "the damaged copy was not damaged"
[ "$(stat -c %s damaged-shard.h5)" = "$(stat -c %s sh.h5)" ] || fail "merge changed the damaged file"
# A run in two shards is named with both files; a shard given twice, as such.
cp sh1.h5 again.h5
expect 2 "run 000001 is in two shards, 'sh1.h5' and 'again.h5': merge takes each shard of one ensemble once" -- "$FALLENS" merge m.h5 sh1.h5 again.h5
expect 2 "'./sh1.h5' is given twice (as 'sh1.h5' before): name each shard once" -- "$FALLENS" merge m.h5 sh1.h5 ./sh1.h5
# A run that does not read is named in its shard, not in the output's temporary file.
cp sh1.h5 bad.h5
"$PY" -c "import h5py; f = h5py.File('bad.h5', 'a'); del f['/runs/000001/timing']"
expect 2 "h5: cannot open group '/runs/000001/timing' in 'bad.h5': object 'timing' doesn't exist" -- "$FALLENS" merge m.h5 sh.h5 bad.h5
[ ! -e m.h5 ] || fail "a refused merge wrote m.h5"
# Merge takes shards: a run file, or a file that is not HDF5, is named as such.
expect 2 "'small.h5' is not an ensemble file (a 'fallens run' file): merge takes the files of fallens ENSEMBLE --shard I/N" -- "$FALLENS" merge m.h5 sh1.h5 small.h5
echo "not HDF5" >notes.h5
expect 2 "h5: cannot open file 'notes.h5': not an HDF5 file" -- "$FALLENS" merge m.h5 sh1.h5 notes.h5
expect 2 "h5: cannot open file 'notes.h5': not an HDF5 file" -- "$FALLENS" summary notes.h5
# A shard damaged on disk (a byte in its middle) is refused by its seal, by merge and summary.
cp sh1.h5 bad.h5
"$PY" -c 'import sys; p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[len(b) // 2] ^= 0x10; open(p, "wb").write(b)' bad.h5
damaged="h5: cannot open file 'bad.h5': damaged: its bytes no longer match the CRC-32 seal fallens wrote at its end"
expect 2 "$damaged" -- "$FALLENS" merge m.h5 sh.h5 bad.h5
expect 2 "$damaged" -- "$FALLENS" summary bad.h5
[ ! -e m.h5 ] || fail "a refused merge wrote m.h5"
# A full disk: the run, a checkpoint and a merge each fail with the OS reason, exit 2, and leave
# no partial file (HDF5 1.10 used to crash on the half-written file at exit, and inside H5Ocopy
# when a merge ran out of room). Needs a tmpfs, which root can mount here.
mkdir tiny
if mount -t tmpfs -o size=16k tmpfs tiny 2>/dev/null; then
  trap 'umount "$W/tiny" 2>/dev/null || true; rm -rf "$W"' EXIT
  set +e
  "$FALLENS" run small.yaml -q -o tiny/full.h5 >out.txt 2>err.txt
  got=$?
  set -e
  [ "$got" -eq 2 ] || fail "run onto a full disk: exit $got: $(cat out.txt err.txt)"
  grep -qx "fallens: h5: cannot .*'tiny/full.h5.partial-[0-9]*': No space left on device" err.txt \
    || fail "run onto a full disk said: $(cat err.txt)"
  [ -z "$(ls -A tiny)" ] || fail "run onto a full disk left: $(ls -A tiny)"
  set +e
  "$FALLENS" ens.yaml -o tiny/ens.h5 >out.txt 2>err.txt
  got=$?
  set -e
  [ "$got" -eq 2 ] || fail "ensemble onto a full disk: exit $got: $(cat out.txt err.txt)"
  # A run file of small.yaml (~30 kB) does not fit: no run is kept, so no --resume hint.
  grep -qx "fallens: cannot write checkpoint 'tiny/ens.h5.d/run-00000[01].h5': No space left on device" err.txt \
    || fail "ensemble onto a full disk said: $(cat err.txt)"
  ! grep -q "kept" err.txt || fail "ensemble onto a full disk claims kept runs: $(cat err.txt)"
  [ -z "$(find tiny -name '*.partial*')" ] && [ ! -e tiny/ens.h5 ] || fail "ensemble onto a full disk left: $(find tiny)"
  # With room again, --resume takes the checkpoint directory up: its fingerprint is whole.
  mount -o remount,size=4m tiny
  expect 0 "wrote tiny/ens.h5 (2 of 2 runs)" -- "$FALLENS" ens.yaml -o tiny/ens.h5 --resume
  rm -rf tiny/*
  mount -o remount,size=16k tiny
  set +e
  "$FALLENS" merge tiny/m.h5 sh.h5 sh1.h5 >out.txt 2>err.txt
  got=$?
  set -e
  [ "$got" -eq 2 ] || fail "merge onto a full disk: exit $got: $(cat out.txt err.txt)"
  # The room it asks for: the shards' bytes and a margin of max(64 KiB, 5 %).
  need=$(( $(stat -c %s sh.h5) + $(stat -c %s sh1.h5) + 65536 ))
  need_kb=$(awk -v b="$need" 'BEGIN { printf "%.0f", b / 1e3 }')
  grep -qx "fallens: cannot write output 'tiny/m.h5': it needs about $need_kb kB and 'tiny' has [0-9]* kB free" err.txt \
    || fail "merge onto a full disk said: $(cat err.txt) (expected about $need_kb kB)"
  [ -z "$(ls -A tiny)" ] || fail "merge onto a full disk left: $(ls -A tiny)"
  # Not even the checkpoint directory's fingerprint fits: the directory goes again (a stamp cut
  # short would read as another ensemble's on --resume).
  dd if=/dev/zero of=tiny/fill bs=1k 2>/dev/null || true
  expect 2 "cannot write 'tiny/ens.h5.d/fingerprint': No space left on device" -- "$FALLENS" ens.yaml -o tiny/ens.h5
  [ ! -e tiny/ens.h5.d ] || fail "a checkpoint directory without its fingerprint was left"
  umount tiny
else
  echo "skip: the full-disk cases (cannot mount a tmpfs here)"
fi
echo "ALL OK"
