#!/usr/bin/env bash
# The ensemble engine end to end under mpirun (ctest label `mpi`):
#   1. -n 1, -n 2 and -n 4 --oversubscribe give identical per-run data;
#   2. a job killed with SIGKILL resumes with --resume, runs only what is missing (and the run of
#      a damaged checkpoint), and the file ends complete, valid (h5dump) and equal to an
#      uninterrupted run;
#   3. a failing run is recorded with its status while the others finish (exit code 3, also
#      when the complete file is resubmitted with --resume);
#   4. SIGTERM: work stops, what arrived is written (complete = 0), exit 143, resumable;
#      target_standard_error keeps the same runs for -n 1, -n 4 and two merged shards, and
#      /summary's cpu_seconds counts the runs it left out;
#   5. an unwritable output is an error (exit 2) before any run starts, and so is a rank that
#      cannot read the ensemble file or reads another plan than rank 0;
#   6. `fallens plan` ends with `total: N runs`; a bad ensemble exits 2 naming file and key;
#   7. `fallens summary FILE` prints the table the ensemble printed, read back from the file,
#      says when a file is incomplete, and names a missing file.
# Usage: test_ensemble.sh FALLENS TINY_ENSEMBLE.yaml
set -euo pipefail
FALLENS=$(readlink -f "$1")
TINY=$(readlink -f "$2")
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
PY=/usr/bin/python3
W=$(mktemp -d /tmp/fallens-ensemble-test.XXXXXX)
export TMPDIR=$W OMPI_MCA_btl_vader_backing_directory=$W
trap 'rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL: $*"; exit 1; }
# compare A.h5 B.h5 N: equal per-run data and exactly N runs (compare_runs.py also says
# "identical: 0 runs" for two files without runs).
compare() {
  local res
  res=$("$PY" "$ROOT/tools/compare_runs.py" "$1" "$2") || fail "per-run data differ: $1 vs $2: $res"
  [ "$res" = "identical: $3 runs" ] || fail "compare $1 $2: '$res', expected 'identical: $3 runs'"
}
# flip_byte FILE AT: one byte of FILE changed in place, at offset AT or, for "mid", in its
# middle, as a disk or a transfer might damage it
flip_byte() {
  "$PY" -c 'import sys; p, at = sys.argv[1:]; b = bytearray(open(p, "rb").read()); b[len(b) // 2 if at == "mid" else int(at)] ^= 0x10; open(p, "wb").write(b)' "$1" "$2"
}
# resume_refused ENSEMBLE OUTPUT MESSAGE WHAT: --resume onto OUTPUT exits 2 saying exactly
# MESSAGE and leaves the file as it was (WHAT names the case in failures)
resume_refused() {
  local before got
  before=$(sha256sum "$2")
  set +e
  mpirun -n 2 "$FALLENS" "$1" -o "$2" --resume >refused.out 2>&1
  got=$?
  set -e
  [ "$got" -eq 2 ] || fail "$4: exit $got, expected 2: $(cat refused.out)"
  grep -qxF "$3" refused.out || fail "$4: $(cat refused.out)"
  [ "$(sha256sum "$2")" = "$before" ] || fail "$4 changed it"
}
# kill_after_checkpoints OUTPUT N [ARGS...]: runs `mpirun -n 2 fallens longer.yaml -o OUTPUT
# ARGS` (log in OUTPUT.log), SIGKILLs the whole job once OUTPUT.d holds N checkpoints (or after
# 30 s), and waits until none of its processes is left
kill_after_checkpoints() {
  local out=$1 want=$2 pid n
  shift 2
  setsid mpirun -n 2 "$FALLENS" longer.yaml -o "$out" "$@" >/dev/null 2>"$out.log" &
  pid=$!
  for _ in $(seq 600); do
    n=$(find "$out.d" -name "run-*.h5" 2>/dev/null | wc -l || true)
    [ "$n" -ge "$want" ] && break
    sleep 0.05
  done
  kill -KILL -- -"$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  pkill -KILL -f "longer.yaml -o $out" 2>/dev/null || true
  for _ in $(seq 200); do pgrep -f "longer.yaml -o $out" >/dev/null || break; sleep 0.05; done
}
# the number of runs `fallens plan` gives for an ensemble ("total: N runs")
plan_runs() { "$FALLENS" plan "$1" | tail -1 | sed -n 's/^total: \([0-9]\+\) runs$/\1/p'; }
N_TINY=$(plan_runs "$TINY")
[ "$N_TINY" -gt 0 ] || fail "no run count from fallens plan $TINY"

echo "== 1. identical per-run data for -n 1, 2, 4"
mpirun -n 1 "$FALLENS" "$TINY" -o n1.h5 >n1.out 2>n1.log || fail "n1 exit $?"
mpirun -n 2 "$FALLENS" "$TINY" -o n2.h5 >/dev/null 2>n2.log || fail "n2 exit $?"
mpirun -n 4 --oversubscribe "$FALLENS" "$TINY" -o n4.h5 >/dev/null 2>n4.log || fail "n4 exit $?"
compare n1.h5 n2.h5 "$N_TINY"
compare n1.h5 n4.h5 "$N_TINY"
h5dump -H n2.h5 >/dev/null || fail "h5dump cannot read n2.h5"
[ ! -e n2.h5.d ] || fail "checkpoint directory left behind after a complete run"

# Seeds beyond int64 keep their value in /runs/*/seed (a uint64; it once wrapped to negative).
sed -n '/^scene/,$p' "$TINY" | sed '/^seeds/,$d' > bigseeds.yaml
printf 'seeds: [9223372036854775808, 18446744073709551615]\n' >> bigseeds.yaml
mpirun -n 2 "$FALLENS" bigseeds.yaml -o bigseeds.h5 >/dev/null 2>bigseeds.log || fail "big seeds exit $?: $(cat bigseeds.log)"
"$PY" -c "
import h5py, sys
f = h5py.File('bigseeds.h5', 'r')
seeds = sorted(int(f['runs'][k].attrs['seed']) for k in f['runs'])
sys.exit(0 if seeds == [2**63, 2**64 - 1] else 'seeds read back: %s' % seeds)" || fail "big seeds not kept"

echo "== 2. SIGKILL, then --resume"
# A longer ensemble: the tiny one with more seeds, more particles and a longer fall, so a kill
# lands mid-way (about 1.5 s here; with 400 particles it took 0.3 s and the job could end
# between the third checkpoint and the kill).
sed -e 's/^\(\s*count:\s*\)[0-9]\+/\1 24/' -e 's/t_end: 0.01}/t_end: 0.1}/' -e 's/count: 100}/count: 1500}/' "$TINY" > longer.yaml
grep -q "count: *24" longer.yaml || fail "could not lengthen the tiny ensemble (needs seeds: {count: N})"
grep -q "t_end: 0.1}" longer.yaml || fail "could not lengthen the tiny ensemble's fall"
[ "$(plan_runs longer.yaml)" = 24 ] || fail "longer.yaml does not plan 24 runs"
kill_after_checkpoints killed.h5 3
done_before=$(find killed.h5.d -name "run-*.h5" | wc -l)
[ "$done_before" -ge 3 ] || fail "no checkpoints before the kill"
[ ! -e killed.h5 ] || fail "a killed job left a file under the final name"
# One checkpoint damaged on disk (a byte in its middle): its seal no longer matches, so the
# resume says so and computes that run again; the file still equals an uninterrupted run's.
damaged=$(find killed.h5.d -name "run-*.h5" | sort | head -n 1)
flip_byte "$damaged" mid
mpirun -n 2 "$FALLENS" longer.yaml -o killed.h5 --resume >resume.out 2>resume.log || fail "resume exit $?"
grep -q "resuming, $((done_before - 1)) of 24 runs already done" resume.out || fail "resume did not reuse the $((done_before - 1)) intact checkpoints: $(cat resume.out)"
grep -qF "[fallens] removed a checkpoint that cannot be used; its run is not done: h5: cannot open file '$damaged': damaged: its bytes no longer match the CRC-32 seal fallens wrote at its end" resume.log \
  || fail "the damaged checkpoint was not named: $(cat resume.log)"
h5dump -H killed.h5 >/dev/null || fail "resumed file unreadable"
mpirun -n 2 "$FALLENS" longer.yaml -o whole.h5 >/dev/null 2>&1 || fail "uninterrupted run failed"
compare killed.h5 whole.h5 24
mpirun -n 2 "$FALLENS" longer.yaml -o killed.h5 --resume >again.out 2>&1 || fail "resume of a complete file failed"
grep -qxF "fallens: killed.h5 is already complete (24 of 24 planned runs)" again.out || fail "a complete file was not recognised"
# A complete output damaged since (here its HDF5 signature) is named as damaged, and left alone.
cp killed.h5 damaged.h5
flip_byte damaged.h5 2
resume_refused longer.yaml damaged.h5 \
  "fallens: damaged.h5 is damaged (its bytes no longer match the CRC-32 seal fallens wrote at its end): --resume would replace it; remove it or choose another output" \
  "--resume onto a damaged output"
# --resume continues, it never replaces: another ensemble's file is refused and left as it was.
resume_refused "$TINY" killed.h5 \
  "fallens: killed.h5 holds a different ensemble: --resume would replace it; remove it or choose another output" \
  "--resume onto another ensemble's file"

# A shard's checkpoints are its own: another shard given the same output refuses them, and
# does not remove them when it finishes (it once did).
kill_after_checkpoints shardk.h5 1 --shard 0/2
[ -n "$(find shardk.h5.d -name 'run-*.h5')" ] || fail "no checkpoint of shard 0/2 before the kill"
set +e
out=$(mpirun -n 2 "$FALLENS" longer.yaml -o shardk.h5 --shard 1/2 --resume 2>&1)
code=$?
set -e
[ "$code" -eq 2 ] || fail "another shard's checkpoints: exit $code, expected 2: $out"
[ "${out%%$'\n'*}" = "fallens: 'shardk.h5.d' holds the checkpoints of shard 0/2 of this ensemble, not of shard 1/2: give each shard its own output" ] \
  || fail "another shard's checkpoints: $out"
[ -n "$(find shardk.h5.d -name 'run-*.h5')" ] || fail "shard 1/2 removed shard 0/2's checkpoints"
# A checkpoint that cannot be read at all (here a directory in its place; on a cluster an I/O
# error, too many open files) is kept and stops the resume, where a damaged one is removed and
# run again; once it reads, the resume goes on.
ckpt=$(find shardk.h5.d -name 'run-*.h5' | sort | head -n 1)
mv "$ckpt" kept-checkpoint.h5
mkdir "$ckpt"
set +e
out=$(mpirun -n 2 "$FALLENS" longer.yaml -o shardk.h5 --shard 0/2 --resume 2>&1)
code=$?
set -e
[ "$code" -eq 2 ] || fail "an unreadable checkpoint: exit $code, expected 2: $out"
[[ "$out" == *"fallens: cannot read checkpoint '$ckpt' ("*"); it is kept: resume again once it reads"* ]] \
  || fail "an unreadable checkpoint: $out"
[ -d "$ckpt" ] || fail "the unreadable checkpoint was removed"
rmdir "$ckpt"
mv kept-checkpoint.h5 "$ckpt"
mpirun -n 2 "$FALLENS" longer.yaml -o shardk.h5 --shard 0/2 --resume >shardk-again.out 2>&1 \
  || fail "resume of shard 0/2 once its checkpoint reads: $(cat shardk-again.out)"
[ ! -e shardk.h5.d ] || fail "shard 0/2's checkpoints left behind after it completed"

echo "== 3. a failing run is recorded, the rest finish"
cat > failing.yaml <<YAML
$(sed -n '/^scene/,$p' "$TINY" | sed '/^seeds/,$d')
seeds: [1, 2]
sweep:
  - key: stability.max_events
    values: [0, 50]
YAML
set +e
mpirun -n 2 "$FALLENS" failing.yaml -o failing.h5 >failing.out 2>failing.log
code=$?
set -e
[ "$code" -eq 3 ] || fail "expected exit 3 for a failed run, got $code: $(tail -3 failing.log)"
# Resubmitted, the complete file is kept as it is, and the exit still says runs failed.
set +e
mpirun -n 2 "$FALLENS" failing.yaml -o failing.h5 --resume >failing-again.out 2>&1
code=$?
set -e
[ "$code" -eq 3 ] || fail "--resume of a complete file with failed runs: exit $code, expected 3: $(cat failing-again.out)"
grep -qxF "fallens: failing.h5 is already complete (4 of 4 planned runs; 2 failed, see /runs/*/status)" failing-again.out \
  || fail "--resume of a complete file with failed runs said: $(cat failing-again.out)"
"$PY" - <<PYCODE || fail "failed runs not recorded"
import h5py
f = h5py.File("failing.h5", "r")
st = {k: f["runs"][k].attrs["status"] for k in f["runs"]}
st = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in st.items()}
assert len(st) == 4, st
assert sorted(st.values()) == ["event_limit", "event_limit", "ok", "ok"], st
assert f.attrs["failed_runs"] == 2
print("  statuses:", st)
PYCODE

echo "== 4. SIGTERM writes what arrived"
# Four times the seeds of longer.yaml: its 24 runs can all finish before the signal lands.
sed -e 's/^\(\s*count:\s*\)[0-9]\+/\1 96/' longer.yaml > term.yaml
grep -q "count: *96" term.yaml || fail "could not lengthen the ensemble for SIGTERM"
[ "$(plan_runs term.yaml)" = 96 ] || fail "term.yaml does not plan 96 runs"
setsid mpirun -n 2 "$FALLENS" term.yaml -o term.h5 >term.out 2>term.log &
PID=$!
for _ in $(seq 600); do
  n=$(find term.h5.d -name "run-*.h5" 2>/dev/null | wc -l || true)
  [ "$n" -ge 2 ] && break
  sleep 0.05
done
# Like Slurm: TERM to fallens itself (rank 0), not to mpirun.
pkill -TERM -f "$FALLENS term.yaml -o term.h5" -P "$PID" || kill -TERM -- -"$PID"
set +e
wait "$PID"
code=$?
set -e
[ "$code" -eq 143 ] || fail "expected exit 143 after SIGTERM, got $code: $(tail -3 term.log)"
h5dump -H term.h5 >/dev/null || fail "file after SIGTERM unreadable"
"$FALLENS" summary term.h5 >term-sum.out 2>&1 || fail "summary of term.h5 exit $?"
[[ "$(head -n 1 term-sum.out)" == *", incomplete (resume with --resume)" ]] || fail "incomplete header: $(head -n 1 term-sum.out)"
"$PY" -c "import h5py,sys; f=h5py.File('term.h5','r'); sys.exit(0 if f.attrs['complete']==0 and len(f['runs'])>=2 else 1)" || fail "SIGTERM file not marked incomplete"
mpirun -n 2 "$FALLENS" term.yaml -o term.h5 --resume >/dev/null 2>&1 || fail "resume after SIGTERM failed"
mpirun -n 2 "$FALLENS" term.yaml -o term-whole.h5 >/dev/null 2>&1 || fail "uninterrupted run of term.yaml failed"
compare term.h5 term-whole.h5 96

echo "== 4b. target_standard_error stops at the same runs whatever the rank count"
# A target the pilot of 8 runs already meets: the point keeps its first 8 seeds of 12, the
# others are skipped or left out, and -n 1 and -n 4 write the same runs.
sed 's/^  count: 6$/  count: 12/' "$TINY" > target.yaml
printf 'target_standard_error: {quantity: gamma, value: 1}\n' >> target.yaml
mpirun -n 1 "$FALLENS" target.yaml -o t1.h5 >t1.out 2>t1.log || fail "target -n 1 exit $?"
mpirun -n 4 --oversubscribe "$FALLENS" target.yaml -o t4.h5 >t4.out 2>t4.log || fail "target -n 4 exit $?"
grep -q "wrote t1.h5 (8 of 12 runs)" t1.out || fail "target -n 1: $(cat t1.out)"
grep -q "wrote t4.h5 (8 of 12 runs)" t4.out || fail "target -n 4: $(cat t4.out)"
compare t1.h5 t4.h5 8
"$PY" -c "import h5py,sys; f=h5py.File('t4.h5','r'); sys.exit(0 if sorted(f['runs']) == ['%06d' % i for i in range(8)] and f.attrs['complete'] == 1 else 1)" || fail "target kept other runs than the first eight seeds"
# Shards each see every other seed: they run all theirs, and the merge applies the target.
mpirun -n 2 "$FALLENS" target.yaml --shard 0/2 -o ts0.h5 >/dev/null 2>&1 || fail "target shard 0 exit $?"
mpirun -n 2 "$FALLENS" target.yaml --shard 1/2 -o ts1.h5 >/dev/null 2>&1 || fail "target shard 1 exit $?"
"$FALLENS" merge tm.h5 ts0.h5 ts1.h5 >tm.out 2>&1 || fail "target merge exit $?"
grep -q "merged 2 shards into tm.h5 (8 of 12 runs)" tm.out || fail "target merge: $(cat tm.out)"
compare tm.h5 t1.h5 8
"$PY" -c "import h5py,sys; f=h5py.File('tm.h5','r'); sys.exit(0 if f.attrs['complete'] == 1 else 1)" || fail "merged target file not complete"
# The runs left out were computed all the same: /summary's cpu_seconds is the CPU spent on every
# run (the shards ran all 12), kept_cpu_seconds that of the 8 in the file. Unsharded, the runs
# left out are those the log names (in flight when the pilot decided).
"$PY" - <<'PYCODE' || fail "the summary's CPU seconds leave out what the runs beyond the target cost"
import h5py, re
def cpu(path):
    with h5py.File(path, "r") as f:
        return [float(f["runs"][k]["timing"].attrs["cpu_seconds"]) for k in f["runs"]]
def summary(path):
    with h5py.File(path, "r") as f:
        return dict(f["summary"].attrs)
spent, kept, s = sum(cpu("ts0.h5") + cpu("ts1.h5")), sum(cpu("tm.h5")), summary("tm.h5")
assert len(cpu("ts0.h5") + cpu("ts1.h5")) == 12 and s["runs"] == 8 and s["left_out_runs"] == 4, s
assert abs(s["cpu_seconds"] - spent) <= 1e-12 * spent, (s["cpu_seconds"], spent)
assert abs(s["kept_cpu_seconds"] - kept) <= 1e-12 * kept, (s["kept_cpu_seconds"], kept)
assert spent > kept, (spent, kept)
for name in ("t1", "t4"):
    m = re.search(r"\] (\d+) runs that ran beyond their point's target are left out", open(name + ".log").read())
    left_out, s, kept = int(m.group(1)) if m else 0, summary(name + ".h5"), sum(cpu(name + ".h5"))
    assert s["left_out_runs"] == left_out, (name, s["left_out_runs"], left_out)
    assert abs(s["kept_cpu_seconds"] - kept) <= 1e-12 * kept, (name, s["kept_cpu_seconds"], kept)
    assert (s["cpu_seconds"] > kept) == (left_out > 0) and s["cpu_seconds"] >= kept, (name, s["cpu_seconds"], kept)
    print("  %s: %d runs left out, CPU %.4g s spent, %.4g s in the file" % (name, left_out, s["cpu_seconds"], kept))
PYCODE
# One shard of two is not the ensemble: the file is written but says so, and the exit is 3.
set +e
"$FALLENS" merge half.h5 ts0.h5 >half.out 2>&1
got=$?
set -e
[ "$got" -eq 3 ] || fail "merge of one shard of two: exit $got, expected 3: $(cat half.out)"
grep -qxF "fallens: half.h5 is incomplete: shards are missing runs (exit 3)" half.out || fail "incomplete merge message: $(cat half.out)"
"$PY" -c "import h5py,sys; f=h5py.File('half.h5','r'); sys.exit(0 if f.attrs['complete'] == 0 else 1)" || fail "half merge not marked incomplete"

echo "== 5. unwritable output"
set +e
out=$(mpirun -n 2 "$FALLENS" "$TINY" -o /nonexistent-dir/x.h5 2>&1)
code=$?
set -e
[ "$code" -eq 2 ] || fail "unwritable output: expected exit 2, got $code"
# Checks read captured output, never `echo | grep -q` pipes: under pipefail an early-exiting grep
# can kill the writer with SIGPIPE and fail a check that matched.
[ "${out%%$'\n'*}" = "fallens: cannot write output '/nonexistent-dir/x.h5': directory '/nonexistent-dir' does not exist" ] \
  || fail "unwritable output message: $out"
[[ "$out" != *"[fallens] run"* ]] || fail "a run started before the output check"

# A complete output in a read-only place (chattr +i: root writes through file modes) is only
# read by --resume, which says it is complete and exits 0 (it once refused it as unwritable).
mkdir archive
cp n1.h5 archive/n1.h5
if chattr +i archive/n1.h5 archive 2>/dev/null; then
  set +e
  out=$(mpirun -n 2 "$FALLENS" "$TINY" -o archive/n1.h5 --resume 2>&1)
  code=$?
  set -e
  chattr -i archive archive/n1.h5
  [ "$code" -eq 0 ] || fail "--resume of a complete read-only output: exit $code: $out"
  [[ "$out" == *"fallens: archive/n1.h5 is already complete ($N_TINY of $N_TINY planned runs)"* ]] \
    || fail "--resume of a complete read-only output: $out"
else
  echo "  (skipped: chattr +i is not supported here)"
fi

echo "== 5b. only rank 0 reads the ensemble"
# The workers get each run's scene from rank 0 and read no file: a worker started with a file it
# cannot read (node-local storage), or with another ensemble (a file edited as the job started),
# runs rank 0's plan, and the file equals the one-rank run's. `timeout` turns a hang into a failure.
sed 's/eps: 0.99,/eps: 0.5,/' "$TINY" > other.yaml
cmp -s "$TINY" other.yaml && fail "could not edit the tiny ensemble's eps"
for worker_input in missing.yaml other.yaml; do
  rm -f agree.h5
  set +e
  out=$(timeout 120 mpirun -n 1 "$FALLENS" "$TINY" -o agree.h5 : -n 1 "$FALLENS" "$worker_input" -o elsewhere.h5 2>&1)
  code=$?
  set -e
  [ "$code" -eq 0 ] || fail "a worker given $worker_input: expected exit 0, got $code: $out"
  [ ! -e elsewhere.h5 ] || fail "a worker wrote its own output"
  compare n1.h5 agree.h5 "$N_TINY"
done

echo "== 6. plan and bad input"
plan=$("$FALLENS" plan "$TINY")
[[ "${plan##*$'\n'}" =~ ^total:\ [0-9]+\ runs$ ]] || fail "plan's last line: ${plan##*$'\n'}"
printf 'scene:\n  contacts:\n    eps: 1.5\nseeds: [1]\n' > bad.yaml
set +e
out=$(mpirun -n 2 "$FALLENS" bad.yaml 2>&1)
code=$?
set -e
[ "$code" -eq 2 ] || fail "bad ensemble: expected exit 2, got $code"
# file, line and key (relative to scene:), the reason, and the run it was found in
[ "${out%%$'\n'*}" = "fallens: bad.yaml:3: contacts.eps: must be in [0, 1], got 1.5 (run 0: seed=1)" ] \
  || fail "bad ensemble message: $out"
[ "$(grep -c "contacts.eps" <<<"$out")" -eq 1 ] || fail "bad ensemble: said other than once, by rank 0: $out"

echo "== 7. fallens summary"
"$FALLENS" summary n1.h5 >sum.out 2>&1 || fail "summary exit $?: $(cat sum.out)"
[[ "$(head -n 1 sum.out)" =~ ^n1\.h5:\ ensemble\ \'.+\',\ $N_TINY\ of\ $N_TINY\ runs$ ]] \
  || fail "summary header: $(head -n 1 sum.out)"
# The same table as the run printed, whose last line says where it wrote.
[ "$(tail -n +2 sum.out)" = "$(sed '$d' n1.out)" ] || fail "summary differs from the ensemble's own:
$(tail -n +2 sum.out)
---
$(sed '$d' n1.out)"
"$FALLENS" summary half.h5 >half-sum.out 2>&1 || fail "summary of half.h5 exit $?"
# Only checkpoints resume an ensemble: a merge lacking shards is told to take them.
[[ "$(head -n 1 half-sum.out)" == *", incomplete (merge again with every shard, each complete: resume one that is not with --resume --shard I/N)" ]] || fail "incomplete merge header: $(head -n 1 half-sum.out)"
set +e
out=$("$FALLENS" summary missing.h5 2>&1)
code=$?
set -e
[ "$code" -eq 2 ] || fail "summary of a missing file: exit $code"
[ "$out" = "fallens: cannot open 'missing.h5': No such file or directory" ] || fail "missing file message: $out"
echo "ALL OK"
