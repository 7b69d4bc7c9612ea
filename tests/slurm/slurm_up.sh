#!/usr/bin/env bash
# Start a private single-node SLURM for the job-array test (root, no systemd):
#   slurm_up.sh DIR   # DIR/slurm.conf (use SLURM_CONF=DIR/slurm.conf), state, spool, pids, logs
# Nothing under /etc/slurm is read or written. munge is the machine's: started if not running,
# with a key made only if there is none. Expects Debian's slurm-wlm and munge installed
# (.ci/run installs them). Safe to run twice.
set -euo pipefail
D=${1:?usage: slurm_up.sh DIR}
[ "$(id -u)" = 0 ] || { echo "needs root"; exit 3; }
install -d -m 0755 "$D" "$D/state" "$D/spool"
command -v slurmctld >/dev/null && command -v munged >/dev/null || { echo "slurm-wlm/munge not installed"; exit 3; }

[ -s /etc/munge/munge.key ] || /usr/sbin/mungekey --create --force
chown munge:munge /etc/munge /etc/munge/munge.key && chmod 0700 /etc/munge && chmod 0600 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
if ! { [ -f /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; }; then
    runuser -u munge -- /usr/sbin/munged && touch "$D/munged.ours"
fi
for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done

HOST=$(hostname -s)
HW=$(/usr/sbin/slurmd -C | head -n1)
MEM=$(( $(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$HW") * 9 / 10 ))
TOPO=$(sed -e 's/^NodeName=[^ ]* //' -e 's/ RealMemory=.*//' <<<"$HW")
cat > "$D/slurm.conf" <<CONF
ClusterName=jamsweep-test
SlurmctldHost=${HOST}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
ReturnToService=2
MailProg=/bin/true
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=300
InactiveLimit=0
KillWait=5
Waittime=0
NodeName=${HOST} NodeAddr=127.0.0.1 ${TOPO} RealMemory=${MEM} State=UNKNOWN
PartitionName=debug Nodes=${HOST} Default=YES MaxTime=INFINITE State=UP
CONF
running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
export SLURM_CONF="$D/slurm.conf"
running "$D/slurmctld.pid" || /usr/sbin/slurmctld -c -f "$SLURM_CONF"
running "$D/slurmd.pid" || /usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 120); do
    [ "$(sinfo -h -o %T 2>/dev/null)" = idle ] && { echo "slurm up"; exit 0; }
    sleep 0.5
done
echo "node not idle after 60 s"; sinfo || true; exit 1
