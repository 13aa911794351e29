#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for tests/workflow/test_slurm_cluster.py and CI.
#
#   tests/cluster/local_slurm.sh start    # install (root, Debian) if missing, configure, start, wait idle
#   tests/cluster/local_slurm.sh status   # exit 0 and print the node line when the node is up
#   tests/cluster/local_slurm.sh stop     # stop the daemons this script started
#
# slurmctld and slurmd run on this host (the node is `hostname -s`, with the CPUs and RealMemory
# `slurmd -C` reports), munged authenticates them; no accounting daemon (job states come from
# squeue/scontrol). State, spool, logs and pid files live in $GRANULAR_WSL_SLURM_DIR
# (default /run/granular-wsl-slurm). The configuration is written to /etc/slurm/slurm.conf,
# where sbatch/squeue look for it, unless a slurm.conf not written by this script is already
# there: then the script stops without touching it.
#
# Exit status: 0 done; 2 cannot run here (not root, no apt-get, packages not installable),
# with the reason on stderr; 1 the daemons did not come up (log excerpts on stderr).
set -euo pipefail
# the daemons (slurmctld, slurmd, munged) live in sbin, which a non-login PATH may lack
export PATH="$PATH:/usr/sbin:/sbin"

RUN_DIR=${GRANULAR_WSL_SLURM_DIR:-/run/granular-wsl-slurm}
CONF=/etc/slurm/slurm.conf
MARK="# written by granular-wsl tests/cluster/local_slurm.sh"
WAIT_S=${GRANULAR_WSL_SLURM_WAIT_S:-60}
NODE=$(hostname -s)

die() { echo "local_slurm.sh: $2" >&2; exit "$1"; }

have_binaries() { command -v slurmctld >/dev/null && command -v slurmd >/dev/null \
    && command -v sbatch >/dev/null && command -v munged >/dev/null; }

install_packages() {
    have_binaries && return 0
    [ "$(id -u)" -eq 0 ] || die 2 "slurm-wlm/munge not installed and not root: cannot install them (run as root, or apt-get install slurm-wlm munge)"
    command -v apt-get >/dev/null || die 2 "slurm-wlm/munge not installed and no apt-get on this system"
    echo "local_slurm.sh: installing slurm-wlm and munge (apt-get)" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >"$RUN_DIR/apt.log" 2>&1 \
        || die 2 "apt-get update failed (no network?); see $RUN_DIR/apt.log"
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >>"$RUN_DIR/apt.log" 2>&1 \
        || die 2 "apt-get install slurm-wlm munge failed; see $RUN_DIR/apt.log"
    have_binaries || die 2 "slurm-wlm/munge installed but slurmctld/slurmd/sbatch/munged not on PATH"
}

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

node_state() { { sinfo -h -n "$NODE" -o %T 2>/dev/null || true; } | head -n1; }

write_conf() {
    if [ -f "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
        die 2 "$CONF exists and was not written by this script; not touching it"
    fi
    local hw
    hw=$(slurmd -C | head -n1)   # NodeName=<host> CPUs=.. Boards=.. ... RealMemory=..
    [[ $hw == NodeName=* ]] || die 1 "slurmd -C printed no node line: $hw"
    hw=${hw/NodeName=* CPUs=/CPUs=}
    mkdir -p /etc/slurm "$RUN_DIR"/{state,spool,log}
    cat >"$CONF.new" <<EOF
$MARK
# A one-node test cluster on $NODE; state under $RUN_DIR.
ClusterName=granular-wsl-test
SlurmctldHost=$NODE
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$RUN_DIR/state
SlurmdSpoolDir=$RUN_DIR/spool
SlurmctldPidFile=$RUN_DIR/slurmctld.pid
SlurmdPidFile=$RUN_DIR/slurmd.pid
SlurmctldLogFile=$RUN_DIR/log/slurmctld.log
SlurmdLogFile=$RUN_DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# containers: no cgroup hierarchy to manage, so track processes by parent pid, no task binding
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
# no accounting daemon; finished jobs stay visible to squeue/scontrol for MinJobAge seconds
# (an hour: the tests read them after the rest of a CI session)
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=3600
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
KillWait=5
InactiveLimit=0
NodeName=$NODE $hw State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
    mv "$CONF.new" "$CONF"
}

start_munge() {
    if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then return 0; fi
    if [ ! -s /etc/munge/munge.key ]; then
        mkdir -p /etc/munge
        if command -v mungekey >/dev/null; then mungekey --create --keyfile=/etc/munge/munge.key --force
        else dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none; fi
    fi
    local u=root
    getent passwd munge >/dev/null && u=munge
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown "$u" /etc/munge/munge.key /run/munge /var/lib/munge /var/log/munge
    chmod 0400 /etc/munge/munge.key
    chmod 0755 /run/munge
    if [ "$u" = munge ]; then runuser -u munge -- munged; else munged --force; fi
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
        sleep 0.1
    done
    die 1 "munged did not start (munge -n | unmunge fails); see /var/log/munge/munged.log"
}

start() {
    mkdir -p "$RUN_DIR"
    if have_binaries; then
        case $(node_state) in
            idle|mixed|allocated) echo "local_slurm.sh: already up: node $NODE $(node_state)"; return 0 ;;
        esac
    fi
    install_packages
    [ "$(id -u)" -eq 0 ] || die 2 "starting slurmctld/slurmd needs root"
    write_conf
    start_munge
    pid_alive "$RUN_DIR/slurmctld.pid" || slurmctld
    pid_alive "$RUN_DIR/slurmd.pid" || slurmd
    local t0=$SECONDS st=""
    while [ $((SECONDS - t0)) -lt "$WAIT_S" ]; do
        st=$(node_state)
        case $st in
            idle|mixed|allocated) echo "local_slurm.sh: up: node $NODE $st ($((SECONDS - t0)) s)"; return 0 ;;
            down*|drain*) scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true ;;
        esac
        sleep 0.5
    done
    echo "local_slurm.sh: node $NODE not idle after $WAIT_S s (state: '${st:-none}')" >&2
    tail -n 20 "$RUN_DIR/log/slurmctld.log" "$RUN_DIR/log/slurmd.log" >&2 2>/dev/null || true
    exit 1
}

stop() {
    local f
    for f in slurmd slurmctld; do
        if pid_alive "$RUN_DIR/$f.pid"; then
            kill "$(cat "$RUN_DIR/$f.pid")"
            for _ in $(seq 50); do pid_alive "$RUN_DIR/$f.pid" || break; sleep 0.1; done
        fi
        rm -f "$RUN_DIR/$f.pid"
    done
    echo "local_slurm.sh: stopped slurmctld and slurmd (munged left running)"
}

status() {
    have_binaries || { echo "local_slurm.sh: SLURM not installed" >&2; exit 3; }
    local st
    st=$(node_state)
    case $st in
        idle|mixed|allocated) echo "node $NODE $st"; exit 0 ;;
        *) echo "local_slurm.sh: node $NODE not up (state: '${st:-no answer from slurmctld}')" >&2; exit 3 ;;
    esac
}

case ${1:-} in
    start) start ;;
    stop) stop ;;
    status) status ;;
    *) echo "usage: $0 start|stop|status" >&2; exit 64 ;;
esac
