#!/usr/bin/env bash
# scripts/slurm/ end to end on a real Slurm: brings up a single-node cluster from Debian's packages (munged,
# slurmctld, slurmd, a generated config, key and state in a temporary folder, every address 127.0.0.1),
# submits driver_stability_sweep --quick as a 3-task job array plus its merge, and checks that the merged
# report equals a single-process run. Then a shard that fails for real (its shard file cannot be written) is
# named by the merge and by status.sh, and --resubmit-failed runs that shard alone, after which the report
# again equals the single run. Every daemon and job process it started is stopped on every exit path.
# Skips (77) where it cannot run: not root, or the packages cannot be installed, or the daemons cannot start.
#   slurm_sweep_test.sh SOURCE_DIR BIN_DIR
set -euo pipefail
root=${1:?usage: slurm_sweep_test.sh SOURCE_DIR BIN_DIR}
bin=${2:?usage: slurm_sweep_test.sh SOURCE_DIR BIN_DIR}
driver=$bin/driver_stability_sweep
[ -x "$driver" ] || { echo "FAIL: no $driver"; exit 1; }
t_start=$(date +%s)
skip() { echo "SKIP: $*"; exit 77; }

# 1. A temporary folder for everything the test makes, removed on every exit path.
tmp=$(mktemp -d /tmp/andp_slurm_test.XXXXXX)
chmod 755 "$tmp"  # munged wants every folder above its socket searchable
pids=()
cleanup() {
  local rc=$? pid p
  trap - EXIT INT TERM
  if [ -n "${SLURM_CONF:-}" ] && [ ${#pids[@]} -gt 0 ]; then  # this cluster's jobs first, then its daemons
    mapfile -t jobs < <(squeue -h -o %i 2>/dev/null || true)
    [ ${#jobs[@]} -eq 0 ] || scancel --quiet "${jobs[@]}" 2>/dev/null || true
  fi
  for ((p = ${#pids[@]} - 1; p >= 0; p--)); do kill -TERM "${pids[p]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  done
  # Job steps outlive slurmd (slurmstepd daemonizes): stop what still works in this test's folders.
  for p in /proc/[0-9]*; do
    case "$(readlink "$p/cwd" 2>/dev/null)" in "$tmp"/*) kill -KILL "${p#/proc/}" 2>/dev/null || true ;; esac
  done
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    for f in "$tmp"/log/*.log; do [ -f "$f" ] && { echo "--- $f (last 15 lines)"; tail -15 "$f"; }; done
  fi
  rm -rf "$tmp"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; exit 1; }
mkdir -p "$tmp/log"

# 2. The packages: Debian's, installed here when root (an apt failure is a skip, not a failure).
have_slurm() {
  local c
  for c in slurmctld slurmd sbatch squeue sinfo scontrol scancel munged munge; do
    command -v "$c" >/dev/null || return 1
  done
}
[ "$(id -u)" -eq 0 ] || skip "needs root (slurmd runs the jobs as root here); as root it installs its packages"
export PATH=$PATH:/usr/sbin  # the daemons live there
if ! have_slurm; then
  echo "installing Slurm and munge (scripts/install_deps.sh --slurm) ..."
  "$root/scripts/install_deps.sh" --slurm >"$tmp/log/install.log" 2>&1 || {
    tail -5 "$tmp/log/install.log"
    skip "cannot install slurmctld slurmd slurm-client munge (log above)"
  }
  have_slurm || skip "Slurm's commands are still missing after installing its packages"
fi

# 3. A private single-node cluster in the temporary folder.
free_port() {  # a TCP port nobody listens on, other than the ones in $*
  local port used=" " hex
  # Listening sockets (state 0A) of /proc/net/tcp*: local address "IP:PORT", the port in hex.
  while read -r hex; do used+="$((16#$hex)) "; done < <(awk 'NR > 1 && $4 == "0A" { sub(/.*:/, "", $2); print $2 }' \
    /proc/net/tcp /proc/net/tcp6 2>/dev/null)
  while :; do
    port=$((20000 + RANDOM % 40000))
    [[ $used == *" $port "* || " $* " == *" $port "* ]] || { echo "$port"; return; }
  done
}

mkdir -p "$tmp/key" "$tmp/run" "$tmp/log" "$tmp/state" "$tmp/spool"
chmod 700 "$tmp/key"
head -c 1024 /dev/urandom >"$tmp/key/munge.key"
chmod 400 "$tmp/key/munge.key"
munged -F --key-file="$tmp/key/munge.key" --socket="$tmp/run/munge.socket" --pid-file="$tmp/run/munged.pid" \
  --log-file="$tmp/log/munged.log" --seed-file="$tmp/run/munged.seed" >"$tmp/log/munged.out.log" 2>&1 &
pids+=($!)
host=$(hostname -s)
node=$(slurmd -C | head -1)  # NodeName=<host> CPUs=... RealMemory=...: this machine as slurmd sees it
[[ $node == NodeName=* ]] || skip "slurmd -C did not describe this machine: $node"
p1=$(free_port) p2=$(free_port "$p1")
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=andptest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$p1
SlurmdPort=$p2
CommunicationParameters=NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/run/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
KillWait=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
for _ in $(seq 50); do [ -S "$tmp/run/munge.socket" ] && break; sleep 0.1; done
[ -S "$tmp/run/munge.socket" ] || { cat "$tmp/log/munged.out.log"; skip "munged did not start (log above)"; }
slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >"$tmp/log/slurmd.out.log" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 120); do
  state=$(sinfo -h -N -n "$host" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null || break 2; done
  sleep 0.5
done
if [ "$state" != idle ]; then
  for f in "$tmp"/log/*.log; do echo "--- $f"; tail -8 "$f"; done
  skip "the single-node Slurm did not come up within 60 s (node state '${state:-none}'; logs above)"
fi
echo "slurm: node $host idle after $(($(date +%s) - t_start)) s (ports $p1, $p2; $tmp)"
passed=0

# 4. The reference: the same driver and options in one process.
export EGL_PLATFORM=surfaceless LP_NUM_THREADS=1
"$driver" --quick --verbose 0 --out "$tmp/single" >/dev/null || fail "single-process run"
"$driver" --quick --seed 2 --verbose 0 --out "$tmp/seed2" >/dev/null || fail "single-process run, seed 2"
same() { python3 "$(dirname "$0")/same_report.py" "$@"; }
# The comparison can fail: another seed's report differs from seed 1's.
same "$tmp/single" "$tmp/seed2" stability_sweep >/dev/null && fail "same_report.py found seed 1 and 2 equal"

submit=$root/scripts/slurm/submit.sh status=$root/scripts/slurm/status.sh
sub=(--only stability_sweep --quick --shards 3 --cpus-per-task 1 --mem 200M --time 5)

# 5. A sweep through submit.sh: 3 array tasks and the merge, all succeed, and the report is the single run's.
t0=$(date +%s)
"$submit" "${sub[@]}" --out "$tmp/results" --run-dir "$tmp/sweep" >"$tmp/submit.out" ||
  { cat "$tmp/submit.out"; fail "submit.sh"; }
grep -q "stability_sweep: 3 shard(s) of 8 jobs" "$tmp/submit.out" || fail "submit.sh plan: $(cat "$tmp/submit.out")"
"$status" "$tmp/sweep" --wait --timeout 300 --poll 1 >"$tmp/status.out" ||
  { cat "$tmp/status.out"; fail "status.sh --wait: the sweep did not succeed"; }
sweep_s=$(($(date +%s) - t0))
same "$tmp/single" "$tmp/results/stability_sweep" stability_sweep || fail "merged report differs from the single run"
for i in 0 1 2; do
  ls "$tmp/sweep/logs/stability_sweep.shard-$i-of-3."*.log >/dev/null 2>&1 || fail "no log of shard $i"
  grep -q "stability_sweep shard $i/3: exit 0" "$tmp/sweep/logs/stability_sweep.shard-$i-of-3."*.log ||
    fail "shard $i's log does not record its exit"
done
ls "$tmp/sweep/logs/stability_sweep.merge."*.log >/dev/null 2>&1 || fail "no log of the merge"
grep -q "1 done, 0 failed" "$tmp/status.out" || fail "status.sh: $(cat "$tmp/status.out")"
"$submit" --resubmit-failed "$tmp/sweep" >"$tmp/nothing.out" || fail "resubmit of a finished run failed"
grep -q "nothing to resubmit" "$tmp/nothing.out" || fail "resubmit of a finished run: $(cat "$tmp/nothing.out")"
echo "sweep: 3 shards and the merge on Slurm in $sweep_s s, report equals the single run"
passed=$((passed + 1))

# 6. A shard that fails for real: a folder where shard 1 writes its file. Submitted held, so the obstacle
# is in place before any task starts.
"$submit" "${sub[@]}" --out "$tmp/results2" --run-dir "$tmp/broken" --hold >"$tmp/submit2.out" ||
  { cat "$tmp/submit2.out"; fail "submit.sh --hold"; }
mkdir -p "$tmp/results2/stability_sweep/shards/stability_sweep.shard-1-of-3.json/obstacle"
# While held, a resubmission is refused: the jobs are still queued.
if "$submit" --resubmit-failed "$tmp/broken" >"$tmp/early.out" 2>&1; then fail "resubmitted a run with queued jobs"; fi
grep -q "still queued or running" "$tmp/early.out" || fail "resubmit refusal: $(cat "$tmp/early.out")"
# shellcheck disable=SC2046  # one job id per word
scontrol release $(cut -f4 "$tmp/broken/jobs.tsv")
rc=0
"$status" "$tmp/broken" --wait --timeout 300 --poll 1 >"$tmp/status2.out" || rc=$?
[ $rc -eq 1 ] || { cat "$tmp/status2.out"; fail "status.sh with a failed shard exited $rc, not 1"; }
grep -q "shard 1/3: FAILED (rc=1" "$tmp/status2.out" || fail "status.sh does not name shard 1: $(cat "$tmp/status2.out")"
for i in 0 2; do
  grep -q "shard $i/3: ok" "$tmp/status2.out" || fail "status.sh: shard $i should be ok: $(cat "$tmp/status2.out")"
done
grep -q "merge: FAILED" "$tmp/status2.out" || fail "status.sh: the merge did not fail: $(cat "$tmp/status2.out")"
grep -q "merge stability_sweep: shard 1/3 failed" "$tmp/broken/logs/stability_sweep.merge."*.log ||
  fail "the merge's log does not name shard 1: $(cat "$tmp/broken/logs/stability_sweep.merge."*.log)"
grep -q "FAILED: 1 of 3 shards did not succeed (shard 1)" "$tmp/broken/logs/stability_sweep.merge."*.log ||
  fail "the merge's log does not say what failed"
[ ! -e "$tmp/results2/stability_sweep/stability_sweep.md" ] || fail "a report was written despite a failed shard"
sed 's/^/  | /' "$tmp/status2.out"
echo "failed shard: named by the merge and by status.sh (above), nothing merged"
passed=$((passed + 1))

# 7. Resubmit only the failed shard (and the merge): shards 0 and 2 keep their first run.
rm -rf "$tmp/results2/stability_sweep/shards/stability_sweep.shard-1-of-3.json"
before0=$(cat "$tmp/broken/state/stability_sweep.shard-0.rc") before2=$(cat "$tmp/broken/state/stability_sweep.shard-2.rc")
"$submit" --resubmit-failed "$tmp/broken" --time 6 >"$tmp/resubmit.out" || { cat "$tmp/resubmit.out"; fail "resubmit"; }
grep -q "(shards 1 of 3)" "$tmp/resubmit.out" || fail "resubmit did not submit shard 1 alone: $(cat "$tmp/resubmit.out")"
"$status" "$tmp/broken" --wait --timeout 300 --poll 1 >"$tmp/status3.out" ||
  { cat "$tmp/status3.out"; fail "status.sh after the resubmission"; }
[ "$(cat "$tmp/broken/state/stability_sweep.shard-0.rc")" = "$before0" ] || fail "shard 0 ran again"
[ "$(cat "$tmp/broken/state/stability_sweep.shard-2.rc")" = "$before2" ] || fail "shard 2 ran again"
[ "$(find "$tmp/broken/logs" -name 'stability_sweep.shard-1-of-3.*.log' | wc -l)" -eq 2 ] ||
  fail "shard 1 should have two logs (two attempts)"
grep -q "time=6" "$tmp/broken/drivers/stability_sweep.env" || fail "the resubmission's --time was not kept"
same "$tmp/single" "$tmp/results2/stability_sweep" stability_sweep || fail "report after the resubmission differs"
echo "resubmission: shard 1 alone, then the merge; report equals the single run"
passed=$((passed + 1))

# 8. Results lost after the run (the report and shard 2's file deleted): status.sh says so, and a resubmission
# runs shard 2 and the merge again, nothing else.
rm "$tmp/results/stability_sweep/stability_sweep.md" "$tmp/results/stability_sweep/shards/stability_sweep.shard-2-of-3.json"
rc=0
"$status" "$tmp/sweep" >"$tmp/status4.out" || rc=$?
[ $rc -eq 1 ] || { cat "$tmp/status4.out"; fail "status.sh with lost results exited $rc, not 1"; }
for want in "shard 2/3: LOST" "report: MISSING"; do
  grep -q "$want" "$tmp/status4.out" || fail "status.sh does not say '$want': $(cat "$tmp/status4.out")"
done
"$submit" --resubmit-failed "$tmp/sweep" >"$tmp/resubmit2.out" || { cat "$tmp/resubmit2.out"; fail "resubmit"; }
grep -q "(shards 2 of 3), merge job" "$tmp/resubmit2.out" || fail "not shard 2 alone: $(cat "$tmp/resubmit2.out")"
"$status" "$tmp/sweep" --wait --timeout 300 --poll 1 >"$tmp/status5.out" ||
  { cat "$tmp/status5.out"; fail "status.sh after resubmitting the lost shard"; }
same "$tmp/single" "$tmp/results/stability_sweep" stability_sweep >/dev/null || fail "report after rerunning the lost shard"
echo "lost results: shard 2 and the merge ran again, report equals the single run"
passed=$((passed + 1))

echo "slurm_sweep: the test's sweep took $sweep_s s on Slurm, the whole test $(($(date +%s) - t_start)) s"
echo "slurm_sweep: $passed passed, 0 failed"
