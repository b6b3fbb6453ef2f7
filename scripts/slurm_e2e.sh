#!/bin/sh
# Opt-in end-to-end test of `convergence --emit-slurm` on a real single-node Slurm (not part
# of `cargo test`). Needs root and Debian's packages (installed here if missing):
#
#   sudo scripts/slurm_e2e.sh            # WORK=/some/dir to keep the outputs there
#
# It writes a one-node slurm.conf for this machine, starts munged, slurmctld and slurmd,
# submits `convergence --quick` as a 2-task job array plus the dependent merge, waits for the
# merge, runs the same study unsharded, and checks that the merged convergence.csv equals
# the unsharded one in every column but wall_seconds. The daemons are stopped at the end
# (KEEP=1 leaves them running).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=${WORK:-$(mktemp -d /tmp/sphbench-slurm.XXXXXX)}
SHARDS=${SHARDS:-2}
log() { printf '%s slurm_e2e: %s\n' "$(date +%T)" "$*"; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    log "installing slurm-wlm and munge"
    DEBIAN_FRONTEND=noninteractive apt-get install -y slurm-wlm munge >/dev/null
fi

host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=sphbench
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MinJobAge=3600
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

log "starting munged, slurmctld and slurmd"
mkdir -p /run/munge /var/lib/munge /var/log/munge
[ -s /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || create-munge-key -f; }
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
chmod 0700 /etc/munge && chmod 0400 /etc/munge/munge.key
pgrep -x munged >/dev/null || runuser -u munge -- /usr/sbin/munged
pgrep -x slurmctld >/dev/null || slurmctld
pgrep -x slurmd >/dev/null || slurmd
stop() {
    [ "${KEEP:-0}" = 1 ] && return
    scontrol shutdown >/dev/null 2>&1 || true
}
trap stop EXIT
for _ in $(seq 60); do
    state=$(sinfo -h -o %T 2>/dev/null | head -1)
    [ "$state" = idle ] && break
    sleep 1
done
[ "$state" = idle ] || { log "the node did not come up (state '$state'); see /var/log/slurm"; exit 1; }
log "node $host is idle ($cpus CPUs)"

cd "$ROOT"
cargo build --release --quiet
B=$ROOT/target/release/sphbench
"$B" convergence --quick --out "$W/sharded" --emit-slurm "$SHARDS"
sh "$W/sharded/slurm/submit.sh"
merge=$(cat "$W/sharded/slurm/merge.jobid")
log "waiting for merge job $merge"
while :; do
    st=$(scontrol show job "$merge" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    case "$st" in
        COMPLETED) break ;;
        PENDING|RUNNING|CONFIGURING|COMPLETING|"") sleep 5 ;;
        *) log "merge job $merge ended $st"; cat "$W/sharded/slurm/"*.log; exit 1 ;;
    esac
done
log "merge job $merge completed"; tail -n 2 "$W/sharded/slurm/merge.log"

log "the same study unsharded"
"$B" convergence --quick --out "$W/plain"
python3 "$ROOT/scripts/same_csv.py" "$W/sharded/convergence.csv" "$W/plain/convergence.csv" "merged CSV == unsharded CSV"
log "ok: outputs in $W"
