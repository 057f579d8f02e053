#!/usr/bin/env bash
# `fallens run` and `fallens plan` from the outside: each bad-input class gives its exact message
# and exit code 2 (command-line mistakes too, not CLI11's own codes); a small scene runs, prints
# its summary and writes a valid file; tools/compare_runs.py finds two runs of one seed equal and
# of two seeds different.
# Usage: test_cli.sh FALLENS PYTHON COMPARE_RUNS_PY
set -euo pipefail
FALLENS=$(readlink -f "$1")
PY=$2
COMPARE=$(readlink -f "$3")
W=$(mktemp -d /tmp/fallens-cli-test.XXXXXX)
trap 'rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL: $*"; exit 1; }
expect() {  # expect CODE "MESSAGE" -- command...
  local code=$1 msg=$2; shift 3
  set +e
  out=$("$@" 2>&1)
  got=$?
  set -e
  [ "$got" -eq "$code" ] || fail "$*: exit $got, expected $code: $out"
  [[ "$out" == *"$msg"* ]] || fail "$*: message '$out' lacks '$msg'"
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
expect 2 "narrow.yaml:1: width_d: must be >= 1 (the container must hold a particle), got 0.5" -- "$FALLENS" run narrow.yaml
expect 2 "unknown.yaml:2: contacts.epsilon: unknown key" -- "$FALLENS" run unknown.yaml
expect 2 "syntax.yaml:" -- "$FALLENS" run syntax.yaml
expect 2 "strip.yaml:3:" -- "$FALLENS" run strip.yaml
expect 2 "cannot open scene file 'missing.yaml': No such file or directory" -- "$FALLENS" run missing.yaml
expect 2 "cannot write output '/nonexistent-dir/x.h5'" -- "$FALLENS" run small.yaml -o /nonexistent-dir/x.h5
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o small.h5 --seed 4
printf 'particles: {count: 60}\nwidth_d: 6.06\nprotocol: {t_relax: 0.005, t_end: 0.01}\nmeasure: {top: {}}\n' > no-energy.yaml
expect 0 "energy residual not measured (the scene's measure block has no energy)" -- "$FALLENS" run no-energy.yaml -o no-energy.h5
h5dump -H small.h5 >/dev/null || fail "small.h5 unreadable"
ls small.h5.partial-* 2>/dev/null && fail "a partial file was left behind"
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o again.h5 --seed 4 -q
expect 0 "energy residual" -- "$FALLENS" run small.yaml -o other.h5 --seed 5 -q
expect 0 "identical: 1 runs" -- "$PY" "$COMPARE" small.h5 again.h5
expect 1 "run  /run@v_rms_t0  attribute " -- "$PY" "$COMPARE" small.h5 other.h5
expect 0 "Usage" -- "$FALLENS" --help
expect 0 "fallens 0." -- "$FALLENS" --version
expect 2 "Usage" -- "$FALLENS"
expect 2 "fallens: The following argument was not expected: --frob" -- "$FALLENS" run small.yaml --frob
expect 2 "fallens: scene is required" -- "$FALLENS" run
expect 2 "fallens: ensemble is required" -- "$FALLENS" plan
expect 2 "fallens: unknown command 'rn' (commands: run, plan, merge, or an ensemble YAML file)" -- "$FALLENS" rn small.yaml
expect 0 "Usage: fallens run" -- "$FALLENS" run --help
echo "ALL OK"
