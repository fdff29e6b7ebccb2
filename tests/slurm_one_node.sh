#!/bin/sh
# A one-node Slurm cluster on localhost, started here for one test: munged,
# slurmctld and slurmd with a private config and spool folder; submits the
# sweep CONFIG through configs/slurm/submit.sh, waits for the merge job,
# and stops the daemons again.
#
#   tests/slurm_one_node.sh RCSIM CONFIG OUT.db
#
# Exit 0: OUT.db holds the merged sweep. Exit 77: Slurm cannot run on this
# machine (the reason is printed); the caller reports a skip, not a pass.
# Anything else is a failure.
set -u
rcsim=$1 config=$2 out=$3
skip() { echo "slurm test skipped: $*"; exit 77; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    [ "$(id -u)" = 0 ] || skip "slurm-wlm and munge are not installed and this is not root"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 \
        || skip "apt-get install slurm-wlm munge failed"
fi
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to start jobs as their user"

work=$(mktemp -d /tmp/rcsim-slurm-XXXXXX)
chmod 755 "$work" # munged runs as the munge user and must reach its folder
pids=""
cleanup() {
    for p in $pids; do kill "$p" 2>/dev/null; done
    sleep 1
    for p in $pids; do kill -9 "$p" 2>/dev/null; done
    pids=""
}
trap cleanup EXIT

# munge: a private key and socket, so a system munged is left alone
mkdir -p "$work/munge"
dd if=/dev/urandom of="$work/munge/key" bs=1024 count=1 2>/dev/null
chown -R munge:munge "$work/munge" 2>/dev/null || skip "no munge user"
mkdir -p "$work/munge/run"; chown munge:munge "$work/munge/run"
chmod 755 "$work/munge" "$work/munge/run"; chmod 400 "$work/munge/key"
sock="$work/munge/run/socket"
runuser -u munge -- munged --foreground --key-file="$work/munge/key" --socket="$sock" \
    --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed" \
    >"$work/munge.out" 2>&1 &
pids="$pids $!"
for _ in $(seq 20); do [ -S "$sock" ] && break; sleep 0.5; done
[ -S "$sock" ] || skip "munged did not start: $(tail -n 2 "$work/munge/log" 2>/dev/null)"

cpus=$(nproc)
mkdir -p "$work/spool" "$work/state"
cat > "$work/slurm.conf" <<CONF
ClusterName=rcsimtest
SlurmctldHost=localhost
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=localhost CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"

sleep 1
slurmctld -D -i -f "$SLURM_CONF" >"$work/ctld.out" 2>&1 &
pids="$pids $!"
slurmd -D -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
pids="$pids $!"

ready=""
for _ in $(seq 30); do
    state=$(sinfo -h -o %T 2>/dev/null)
    case "$state" in idle*|mixed*) ready=1; break ;; esac
    sleep 1
done
if [ -z "$ready" ]; then
    tail -5 "$work/slurmctld.log" "$work/slurmd.log" 2>/dev/null
    skip "the node did not come up within 30 s (state '${state:-none}'; logs in $work)"
fi

rm -f "$out"
SHARDS="$work/shards" RCSIM="$rcsim" sh "$(dirname "$0")/../configs/slurm/submit.sh" \
    "$config" "$out" || { echo "submit failed"; exit 1; }
for _ in $(seq 600); do
    [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
    sleep 1
done
if [ -n "$(squeue -h -o %i)" ]; then
    echo "slurm jobs still queued after 600 s:"; squeue; exit 1
fi
cat "$work"/shards/merge-*.out
[ -f "$out" ] || { echo "the merge job wrote no database"; cat "$work"/shards/slurm-*.out; exit 1; }
cleanup
rm -rf "$work"
exit 0
