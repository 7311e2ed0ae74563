#!/usr/bin/env bash
# End-to-end test of the `andp` command line as a user runs it: the worked example of the README, then
# every kind of bad input, each of which must exit non-zero with a message naming the input.
set -uo pipefail
andp=${1:?usage: cli_test.sh path/to/andp}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fails=0 passes=0
ok() { passes=$((passes + 1)); }
bad() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

# expect_error "description" "text the message must contain" cmd...
expect_error() {
  local what=$1 needle=$2; shift 2
  local out status
  out=$("$@" 2>&1); status=$?
  if [ $status -eq 0 ]; then bad "$what: exited 0"; return; fi
  if [ $status -ge 128 ]; then bad "$what: crashed (status $status)"; return; fi
  case "$out" in *"$needle"*) ok ;; *) bad "$what: message lacks '$needle': $out" ;; esac
}
expect_ok() {
  local what=$1; shift
  if "$@" >"$dir/out.txt" 2>&1; then ok; else bad "$what: $(tail -5 "$dir/out.txt")"; fi
}

# The worked example.
expect_ok "synth" "$andp" synth --shape angle --samples 300 -o "$dir/demos.csv"
expect_ok "train" "$andp" train --demos "$dir/demos.csv" -o "$dir/model.json" --epochs 40 --lbfgs-evals 60 -q
expect_ok "info" "$andp" info -m "$dir/model.json"
expect_ok "check" "$andp" check -m "$dir/model.json" --starts 100 --json "$dir/cert.json"
grep -q '"passed": true' "$dir/cert.json" && ok || bad "certificate JSON does not say passed"
grep -q '"guaranteed_time"' "$dir/cert.json" && grep -q '"v_tolerance"' "$dir/cert.json" && ok ||
  bad "certificate JSON lacks the guaranteed time or the V tolerance"
"$andp" check -m "$dir/model.json" --starts 50 >"$dir/check.txt" 2>&1
grep -q "guaranteed time" "$dir/check.txt" && grep -q "resolves the fastest system" "$dir/check.txt" && ok ||
  bad "check output lacks the proof's guaranteed time or the step's resolution: $(cat "$dir/check.txt")"
expect_ok "check with --horizon and --dt" "$andp" check -m "$dir/model.json" --starts 30 --horizon 300 --dt 0.01
# A horizon below the guaranteed time: not every start arrives, exit 3, and the report says why.
"$andp" check -m "$dir/model.json" --starts 30 --horizon 0.5 >"$dir/short.txt" 2>&1
[ $? -eq 3 ] && grep -q "below the guaranteed time" "$dir/short.txt" && ok ||
  bad "a short --horizon should exit 3 naming the guaranteed time: $(tail -3 "$dir/short.txt")"
expect_ok "eval" "$andp" eval -m "$dir/model.json" --demos "$dir/demos.csv" --json "$dir/eval.json"
grep -q '"converged": 4' "$dir/eval.json" && ok || bad "not every demo rollout converged: $(cat "$dir/eval.json" | head -20)"
expect_ok "rollout" "$andp" rollout -m "$dir/model.json" --start 40,40 --steps 500 -o "$dir/roll.csv"
[ "$(grep -vc '^#' "$dir/roll.csv")" -eq 502 ] && ok || bad "rollout CSV should hold a header and 501 samples"
# The default Euler step is lowered inside the certified bound and says so; a user step above it warns.
"$andp" rollout -m "$dir/model.json" --start 40,40 --steps 10 -o "$dir/r1.csv" 2>"$dir/r1.err" >/dev/null
grep -q "half the certified Euler bound" "$dir/r1.err" && ! grep -q warning "$dir/r1.err" && ok ||
  bad "default rollout step not reported: $(cat "$dir/r1.err")"
"$andp" rollout -m "$dir/model.json" --start 40,40 --steps 10 --dt 0.5 -o "$dir/r2.csv" 2>"$dir/r2.err" >/dev/null
grep -q "warning: --dt 0.5 s is not below the model's certified Euler step bound" "$dir/r2.err" && ok ||
  bad "no warning for --dt above the Euler bound: $(cat "$dir/r2.err")"
"$andp" rollout -m "$dir/model.json" --start 40,40 --steps 10 --dt 0.5 --integrator rk4 -o "$dir/r3.csv" \
  2>"$dir/r3.err" >/dev/null
! grep -q warning "$dir/r3.err" && ok || bad "RK4 rollout should not warn about the Euler bound"
expect_ok "plot" "$andp" plot -m "$dir/model.json" --demos "$dir/demos.csv" -o "$dir/field.png"
[ -s "$dir/field.png" ] && ok || bad "plot wrote no PNG"
expect_ok "plot time series" "$andp" plot -m "$dir/model.json" --demos "$dir/demos.csv" --time-series -o "$dir/ts.png"
expect_ok "train bc" "$andp" train --kind bc --demos "$dir/demos.csv" -o "$dir/bc.json" --epochs 20 --lbfgs-evals 20 -q
"$andp" check -m "$dir/bc.json" --starts 50 >/dev/null 2>&1; [ $? -ne 0 ] && ok || bad "bc check should not pass"
# The paper's Euclidean Lyapunov function and no corrective copies, on request; ANDP options refused elsewhere.
expect_ok "train euclidean" "$andp" train --demos "$dir/demos.csv" -o "$dir/euclid.json" --metric euclidean \
  --corrective-copies 0 --epochs 20 --lbfgs-evals 20 -q
grep -q '"learned_metric": false' "$dir/euclid.json" && grep -q '"corrective_copies": 0' "$dir/euclid.json" &&
  grep -q '"learned_metric": true' "$dir/model.json" && ok ||
  bad "--metric euclidean / --corrective-copies 0 not in the model file (or the default metric not learned)"
expect_error "metric on bc" "applies to --kind andp only" "$andp" train --kind bc --demos "$dir/demos.csv" \
  -o "$dir/x.json" --metric euclidean
expect_error "bad metric" "--metric" "$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" --metric quadratic

# Bad input: each exits non-zero, names the input, and never crashes.
expect_error "missing demo file" "nope.csv" "$andp" train --demos "$dir/nope.csv" -o "$dir/x.json"
: >"$dir/empty.csv"
expect_error "empty demo file" "empty.csv" "$andp" train --demos "$dir/empty.csv" -o "$dir/x.json"
printf 'demo,t,x,y\n1,0,1,2\n1,0.1,1,2,3\n' >"$dir/cols.csv"
expect_error "wrong column count" "cols.csv:3" "$andp" train --demos "$dir/cols.csv" -o "$dir/x.json"
printf 'demo,t,x,y\n1,0,1,2\n1,0.1,nan,2\n1,0.2,0,0\n' >"$dir/nan.csv"
expect_error "NaN in demos" "nan.csv:3" "$andp" train --demos "$dir/nan.csv" -o "$dir/x.json"
printf 'demo,t,x,y\n1,0,1,2\n1,0.1,inf,2\n' >"$dir/inf.csv"
expect_error "Inf in demos" "inf.csv:3" "$andp" train --demos "$dir/inf.csv" -o "$dir/x.json"
printf 'demo,t,x,y\n1,0,1,2\n2,0,1,2\n2,0.1,0,0\n' >"$dir/one.csv"
expect_error "one-sample demo" "1 sample" "$andp" train --demos "$dir/one.csv" -o "$dir/x.json"
printf 'demo,t,x,y,z\n1,0,1,2,3\n1,0.1,0,1,0\n1,0.2,0,0,0\n' >"$dir/3d.csv"
expect_error "state dimension mismatch" "3 state columns but the model expects 2" \
  "$andp" eval -m "$dir/model.json" --demos "$dir/3d.csv"
expect_error "controlled dim too large" "--controlled-dim 5" \
  "$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" --controlled-dim 5
expect_error "missing model" "absent.json" "$andp" check -m "$dir/absent.json"
head -c 300 "$dir/model.json" >"$dir/trunc.json"
expect_error "truncated model" "trunc.json: not valid JSON" "$andp" info -m "$dir/trunc.json"
sed 's/"version": 1/"version": 9/' "$dir/model.json" >"$dir/v9.json"
expect_error "wrong model version" "unsupported version 9" "$andp" info -m "$dir/v9.json"
expect_error "bad start vector" "--start" "$andp" rollout -m "$dir/model.json" --start 1,abc -o "$dir/r.csv"
expect_error "start of wrong size" "expected 2" "$andp" rollout -m "$dir/model.json" --start 1,2,3 -o "$dir/r.csv"
expect_error "bad attractor" "--attractor" "$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" --attractor 1
expect_error "unknown optimizer" "--optimizer" \
  "$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" --optimizer sgd -q
expect_error "unwritable output" "x.json" "$andp" train --demos "$dir/demos.csv" -o "$dir/model.json/x.json" -q \
  --epochs 1 --lbfgs-evals 1
expect_error "negative horizon" "--horizon: must be a finite number > 0, got '-1'" \
  "$andp" check -m "$dir/model.json" --horizon -1
expect_error "zero horizon" "--horizon" "$andp" check -m "$dir/model.json" --horizon 0
expect_error "horizon not a number" "--horizon" "$andp" check -m "$dir/model.json" --horizon abc
expect_error "zero check dt" "--dt: must be a finite number > 0, got '0'" "$andp" check -m "$dir/model.json" --dt 0
expect_error "infinite check dt" "--dt" "$andp" check -m "$dir/model.json" --dt inf
expect_error "negative rollout dt" "--dt" "$andp" rollout -m "$dir/model.json" --start 1,2 --dt -0.1 -o "$dir/r.csv"
expect_error "no subcommand" "subcommand" "$andp"


# Hostile input: every option is checked against its range and named; special files are refused at once;
# an output never overwrites an input.
for bad_option in "--validation 1.5" "--systems 0" "--hidden 0" "--hidden 2147483647" "--controlled-dim 0" \
  "--controlled-dim -1" "--patience -1" "--lbfgs-evals 0" "--weight-decay -0.1" "--max-seconds -5" \
  "--epochs -1" "--lr 0" "--lr inf" "--smoothing 4" "--eps-fraction 0" "--activation sigmoid"; do
  # shellcheck disable=SC2086
  expect_error "train $bad_option" "${bad_option%% *}" "$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" -q \
    $bad_option
done
expect_error "rollout steps overflow" "--steps" "$andp" rollout -m "$dir/model.json" --start 1,2 --steps 2147483647 \
  -o "$dir/r.csv"
for scale in -5 0 nan; do
  expect_error "check --box-scale $scale" "--box-scale" "$andp" check -m "$dir/model.json" --box-scale "$scale"
done
expect_error "check --starts 0" "--starts" "$andp" check -m "$dir/model.json" --starts 0
expect_error "plot --dims -0.5,1" "--dims" "$andp" plot -m "$dir/model.json" --demos "$dir/demos.csv" --dims -0.5,1 \
  -o "$dir/p.png"
python3 -c "
import sys
n = 100000
print('demo,t,' + ','.join('x%d' % k for k in range(n)))
for j in range(3): print('1,%d,' % j + ','.join(['0.5'] * n))" >"$dir/wide.csv"
expect_error "100000 state columns" "at most 256 state columns" timeout 20 "$andp" train --demos "$dir/wide.csv" \
  -o "$dir/x.json" -q
expect_error "plot to a .pdf name" "writes PNG only" "$andp" plot -m "$dir/model.json" --demos "$dir/demos.csv" \
  -o "$dir/field.pdf"
mkfifo "$dir/fifo"
expect_error "FIFO as demos" "FIFO" timeout 10 "$andp" train --demos "$dir/fifo" -o "$dir/x.json" -q
expect_error "FIFO as model" "FIFO" timeout 10 "$andp" info -m "$dir/fifo"
expect_error "/dev/zero as model" "is a device" timeout 10 "$andp" info -m /dev/zero
expect_error "/dev/zero as demos" "is a device" timeout 10 "$andp" train --demos /dev/zero -o "$dir/x.json" -q
cp "$dir/demos.csv" "$dir/keep.csv"
expect_error "train over its demos" "is the input file" "$andp" train --demos "$dir/keep.csv" -o "$dir/keep.csv" -q
cmp -s "$dir/demos.csv" "$dir/keep.csv" && ok || bad "train overwrote its input"
cp "$dir/model.json" "$dir/keep.json"
expect_error "rollout over the model" "is the input file" "$andp" rollout -m "$dir/keep.json" --start 1,2 \
  -o "$dir/keep.json"
cp "$dir/demos.csv" "$dir/demos_named.png"  # a demo file under a .png name: the output check still sees it
expect_error "plot over the demos" "is the input file" "$andp" plot -m "$dir/model.json" \
  --demos "$dir/demos_named.png" -o "$dir/demos_named.png"
expect_error "check --json over the model" "is the input file" "$andp" check -m "$dir/keep.json" --json "$dir/keep.json"
cmp -s "$dir/model.json" "$dir/keep.json" && ok || bad "a command overwrote its model file"
python3 - "$dir/model.json" "$dir/bad_velocity.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); j["training"]["velocity"]["smoothing_window"] = "x"
json.dump(j, open(sys.argv[2], "w"))
PY
for cmd in info check; do
  expect_error "bad training.velocity ($cmd)" "bad_velocity.json: field 'training.velocity'" \
    "$andp" "$cmd" -m "$dir/bad_velocity.json"
done
expect_error "bad training.velocity (eval)" "bad_velocity.json: field 'training.velocity'" \
  "$andp" eval -m "$dir/bad_velocity.json" --demos "$dir/demos.csv"
# The certificate cannot pass on nothing: a model whose scale overflows double, a box shrunk onto x*.
python3 - "$dir/model.json" "$dir" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); d = sys.argv[2]
k = json.loads(json.dumps(j)); k["andp"]["eps"] = 1e300; json.dump(k, open(d + "/eps.json", "w"))
k = json.loads(json.dumps(j)); a = k["andp"]["attractor"]
k["training"]["data"]["box_lo"] = a; k["training"]["data"]["box_hi"] = [v + 1e-9 for v in a]
json.dump(k, open(d + "/shrunk.json", "w"))
PY
for m in eps shrunk; do
  "$andp" check -m "$dir/$m.json" --starts 20 >"$dir/$m.txt" 2>&1; status=$?
  if [ $status -eq 3 ] && grep -q "FAILED: nothing was certified" "$dir/$m.txt"; then ok; else
    bad "check of the $m model: exit $status, $(tail -3 "$dir/$m.txt")"; fi
done
# An image ANDP without --image: the matrix part only, exit 4, never PASSED. A small CNN model is written
# by hand (8x8 picture); its parameter count comes from the loader's own message.
python3 - "$dir" <<'PY'
import json, sys
d = sys.argv[1]
def model(n):
    return {"format": "andp-model", "version": 1, "kind": "andp", "state_dim": 2, "controlled_dim": 2,
            "andp": {"num_systems": 2, "eps": 0.1, "learned_metric": False, "attractor": [0, 0]},
            "network": {"kind": "cnn", "height": 8, "width": 8, "channels": [1], "kernel": 3, "pool": 2,
                        "controlled_dim": 2, "fc_hidden": [4], "outputs": 2, "activation": "relu",
                        "pixel_mean": 0, "pixel_std": 1, "xc_mean": [0, 0], "xc_std": [1, 1]},
            "num_params": n, "params": [0.1] * n,
            "training": {"data": {"box_lo": [-1, -1], "box_hi": [1, 1]}}}
json.dump(model(1), open(d + "/image_probe.json", "w"))
PY
n=$("$andp" info -m "$dir/image_probe.json" 2>&1 | sed -n 's/.*architecture has \([0-9]*\).*/\1/p')
python3 - "$dir" "$n" <<'PY'
import json, sys
d, n = sys.argv[1], int(sys.argv[2])
j = json.load(open(d + "/image_probe.json")); j["num_params"] = n; j["params"] = [0.1] * n
json.dump(j, open(d + "/image_model.json", "w"))
PY
"$andp" check -m "$dir/image_model.json" --starts 20 >"$dir/image_check.txt" 2>&1; status=$?
if [ $status -eq 4 ] && grep -q "matrix part only, NOT certified" "$dir/image_check.txt" &&
  ! grep -q PASSED "$dir/image_check.txt"; then ok; else
  bad "image model without --image: exit $status, $(head -3 "$dir/image_check.txt")"; fi

# The method is --kind; --model in train says so.
expect_error "train --model" "--kind" "$andp" train --model bc --demos "$dir/demos.csv" -o "$dir/x.json" -q
expect_ok "train seds" "$andp" train --kind seds --demos "$dir/demos.csv" -o "$dir/seds.json" -q
# SEDS is stable by construction: andp check certifies it in two parts, like an ANDP (its mu, sigma and
# guaranteed time), and PASSED means its RK4 check agrees.
"$andp" check -m "$dir/seds.json" --starts 200 --json "$dir/seds_cert.json" >"$dir/seds_check.txt" 2>&1; status=$?
grep -q "SEDS (xdot = sum_k h_k(x) A_k (x - x\*)" "$dir/seds_check.txt" && grep -q "guaranteed time" "$dir/seds_check.txt" &&
  grep -q "all symmetric parts positive definite: yes" "$dir/seds_check.txt" &&
  { { [ $status -eq 0 ] && grep -q "stability certificate: PASSED" "$dir/seds_check.txt"; } ||
    { [ $status -eq 4 ] && grep -q "NOT CHECKED" "$dir/seds_check.txt"; }; } && ok ||
  bad "SEDS certificate: exit $status, $(head -12 "$dir/seds_check.txt")"
# LPV-DS likewise, in the metric of its learned P; andp info reports its Lyapunov constraint.
expect_ok "train lpvds" "$andp" train --kind lpvds --demos "$dir/demos.csv" -o "$dir/lpvds.json" -q
"$andp" check -m "$dir/lpvds.json" --starts 200 >"$dir/lpvds_check.txt" 2>&1; status=$?
grep -q "LPV-DS (xdot = sum_k gamma_k(x) A_k (x - x\*)" "$dir/lpvds_check.txt" &&
  grep -q "all symmetric parts positive definite: yes" "$dir/lpvds_check.txt" &&
  { { [ $status -eq 0 ] && grep -q "stability certificate: PASSED" "$dir/lpvds_check.txt"; } ||
    { [ $status -eq 4 ] && grep -q "NOT CHECKED" "$dir/lpvds_check.txt"; }; } && ok ||
  bad "LPV-DS certificate: exit $status, $(head -12 "$dir/lpvds_check.txt")"
"$andp" info -m "$dir/lpvds.json" 2>&1 | grep -q "max lambda_max(A_k^T P + P A_k): -" && ok ||
  bad "andp info on an LPV-DS model: $("$andp" info -m "$dir/lpvds.json" 2>&1 | head -5)"
# The DMP (time-indexed): trained from the demos' times, rolled out in the demos' columns, scored by eval on
# its rollouts; check and plot say why they do not apply.
expect_ok "train dmp" "$andp" train --kind dmp --demos "$dir/demos.csv" -o "$dir/dmp.json" -q
expect_ok "rollout dmp" "$andp" rollout -m "$dir/dmp.json" --demos "$dir/demos.csv" -o "$dir/dmp_rollout.csv"
head -2 "$dir/dmp_rollout.csv" | tail -1 | grep -q '^demo,t,x,y$' && ok ||
  bad "dmp rollout columns: $(head -2 "$dir/dmp_rollout.csv" | tail -1)"
"$andp" eval -m "$dir/dmp.json" --demos "$dir/demos.csv" 2>&1 | grep -q "converged (final distance < .*): 4/4" &&
  ok || bad "andp eval on a DMP: $("$andp" eval -m "$dir/dmp.json" --demos "$dir/demos.csv" 2>&1 | tail -3)"
"$andp" info -m "$dir/dmp.json" 2>&1 | grep -q "DMP (time-indexed): 30 bases per dimension" && ok ||
  bad "andp info on a DMP: $("$andp" info -m "$dir/dmp.json" 2>&1 | tail -3)"
expect_error "check dmp" "time-indexed" "$andp" check -m "$dir/dmp.json"
expect_error "plot dmp" "no streamlines" "$andp" plot -m "$dir/dmp.json" --demos "$dir/demos.csv" -o "$dir/dmp.png"
# A loss curve beside the model: one row per Adam epoch (40 here) after the header.
rows=$(grep -c '^adam,' "$dir/model.loss.csv" 2>/dev/null || echo 0)
[ "$rows" -eq 40 ] && head -1 "$dir/model.loss.csv" | grep -q '^stage,step,train_loss,validation_loss$' && ok ||
  bad "model.loss.csv: $rows Adam rows, header $(head -1 "$dir/model.loss.csv" 2>&1)"
# Options from a file (CLI11's TOML/INI reader); an unknown key is an error naming it.
printf '[train]\nepochs = 3\nlbfgs-evals = 2\nsystems = 3\n' >"$dir/train.toml"
expect_ok "train --config" "$andp" --config "$dir/train.toml" train --demos "$dir/demos.csv" -o "$dir/cfg.json" -q
"$andp" info -m "$dir/cfg.json" | grep -q "systems N: 3" && ok || bad "--config: systems not read from the file"
printf '[train]\nepochz = 3\n' >"$dir/typo.toml"
expect_error "config with an unknown key" "epochz" "$andp" --config "$dir/typo.toml" train --demos "$dir/demos.csv" \
  -o "$dir/x.json" -q
# Ctrl-C during training keeps the best model so far (exit 130) and the file loads.
"$andp" train --demos "$dir/demos.csv" -o "$dir/interrupted.json" --epochs 1000000 --patience 0 -q \
  >"$dir/int.txt" 2>&1 &
pid=$!
sleep 3  # loading takes milliseconds: it is training by then (a million epochs take hours)
kill -INT $pid
wait $pid; status=$?
if [ $status -eq 130 ] && grep -q "interrupted: wrote the best model so far" "$dir/int.txt" &&
  "$andp" info -m "$dir/interrupted.json" | grep -q '"stop_reason":"interrupted"'; then ok; else
  bad "Ctrl-C during training: exit $status, $(cat "$dir/int.txt")"; fi

# Verbosity never changes a result: -q, the default and -v train the same model, byte for byte but for the
# wall-clock fields (the provenance's time and the training's seconds), and the same loss curve.
for v in q default v; do
  flag=(); [ $v = default ] || flag=(-$v)
  mkdir -p "$dir/verb_$v"  # the same relative output name in each: the model records it
  (cd "$dir/verb_$v" && "$andp" train --demos "$dir/demos.csv" -o model.json --epochs 30 --lbfgs-evals 80 \
    "${flag[@]}" >"$dir/verb_$v.txt" 2>&1) || bad "train ${flag[*]}: $(tail -3 "$dir/verb_$v.txt")"
  grep -v -e '"seconds"' -e '"started_utc"' "$dir/verb_$v/model.json" >"$dir/verb_$v.cmp"
  cp "$dir/verb_$v/model.loss.csv" "$dir/verb_$v.loss.csv"
  cp "$dir/verb_$v/model.json" "$dir/verb_$v.json"
done
cmp -s "$dir/verb_q.cmp" "$dir/verb_default.cmp" && cmp -s "$dir/verb_v.cmp" "$dir/verb_default.cmp" &&
  cmp -s "$dir/verb_q.loss.csv" "$dir/verb_default.loss.csv" && cmp -s "$dir/verb_v.loss.csv" "$dir/verb_default.loss.csv" &&
  ok || bad "-q, default and -v trained different models: $(diff "$dir/verb_q.cmp" "$dir/verb_default.cmp" | head -5)"
[ "$(grep -c 'adam epoch' "$dir/verb_v.txt")" -eq "$(grep -c '^adam,' "$dir/verb_v.loss.csv")" ] &&
  ! grep -q '^\[' "$dir/verb_q.txt" && ok || bad "-v should print every Adam epoch and -q no progress line"
grep -q '"checkpoint_every": 25' "$dir/verb_q.json" && ! grep -q '"print_every"' "$dir/verb_q.json" && ok ||
  bad "the model file should record checkpoint_every and not the printing interval"

# Command-line errors: the CLI's own format and exit status, with a suggestion for a misspelt option.
"$andp" train --demos "$dir/demos.csv" -o "$dir/x.json" --epoch 10 >"$dir/typo.txt" 2>&1; status=$?
[ $status -eq 1 ] && grep -q "^andp: error: " "$dir/typo.txt" && grep -q "did you mean --epochs?" "$dir/typo.txt" && ok ||
  bad "--epoch: exit $status, $(cat "$dir/typo.txt")"
"$andp" rollout -m "$dir/model.json" -o "$dir/x.csv" --start >"$dir/noarg.txt" 2>&1; status=$?
[ $status -eq 1 ] && grep -q "^andp: error: " "$dir/noarg.txt" && ok || bad "--start without a value: exit $status"
"$andp" train --help >/dev/null 2>&1 && ok || bad "--help should exit 0"

# A rollout without --steps runs until it is within the convergence radius, and says so; one from far
# outside the training box warns.
"$andp" rollout -m "$dir/model.json" --start 40,40 -o "$dir/auto.csv" 2>"$dir/auto.err" >/dev/null
grep -q "within r = " "$dir/auto.err" && ! grep -q warning "$dir/auto.err" && ok ||
  bad "default rollout did not stop within the radius: $(cat "$dir/auto.err")"
"$andp" rollout -m "$dir/model.json" --start 400,-300 -o "$dir/far.csv" 2>"$dir/far.err" >/dev/null
grep -q "warning: 1 rollout start outside 3x the training data box" "$dir/far.err" && grep -q "within r = " "$dir/far.err" &&
  ok || bad "a start far outside the box: $(cat "$dir/far.err")"
/usr/bin/python3 - "$dir/demos.csv" "$dir/big.csv" <<'PY'
import sys
rows = open(sys.argv[1]).read().splitlines()
out = [r if r.startswith("#") or r.startswith("demo") else ",".join(
    [*r.split(",")[:2], *(str(10 * float(v)) for v in r.split(",")[2:])]) for r in rows]
open(sys.argv[2], "w").write("\n".join(out) + "\n")
PY
"$andp" eval -m "$dir/model.json" --demos "$dir/big.csv" >"$dir/big.txt" 2>&1
grep -q "demo samples outside 3x the training data box" "$dir/big.txt" && ok ||
  bad "eval on demos 10x the training box should warn: $(head -3 "$dir/big.txt")"

# A certificate always finishes: a model whose first 32 parameters underflow its softplus diagonals, and a
# check capped by --max-steps, end in bounded time, NOT CHECKED (exit 4) or FAILED, never hanging.
/usr/bin/python3 - "$dir/model.json" "$dir/broken.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
p = m["params"]
for k in range(32):
    p[k] = -800.0
json.dump(m, open(sys.argv[2], "w"))
PY
t0=$(date +%s)
timeout 600 "$andp" check -m "$dir/broken.json" --starts 20 >"$dir/broken.txt" 2>&1; status=$?
[ $status -eq 4 ] && grep -q "(a) proof" "$dir/broken.txt" && grep -q "NOT CHECKED" "$dir/broken.txt" && ok ||
  bad "check of the underflowed model: exit $status after $(( $(date +%s) - t0 )) s: $(tail -3 "$dir/broken.txt")"
"$andp" check -m "$dir/model.json" --starts 20 --max-steps 3 >"$dir/capped.txt" 2>&1; status=$?
[ $status -eq 4 ] && grep -q "stability certificate: NOT CHECKED" "$dir/capped.txt" &&
  grep -q "above the budget of 3 (--max-steps)" "$dir/capped.txt" && ok ||
  bad "a check capped by --max-steps: exit $status, $(tail -3 "$dir/capped.txt")"

echo "cli: $passes passed, $fails failed"
[ $fails -eq 0 ]
