#!/usr/bin/env bash
# Proves the Slurm path for real, on this machine: installs a single-node Slurm from Debian's
# packages (slurm-wlm, munge), starts munged, slurmctld and slurmd on localhost as root with
# no cgroups, renders a scene as a job array of parts with a dependent merge
# (cluster/submit-slurm.sh), checks that the merged EXR is bit-identical to one render of
# the same scene, and stops the daemons. Needs root; takes a few minutes the first time.
#
# Usage: bash cluster/slurm-test.sh [SCENE] [SPP] [TASKS]   (from the repository root)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-scenes/default.toml}
spp=${2:-64}
tasks=${3:-4}
flags=(--width 160 --height 120 --layers variance)
start=$(date +%s)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
cargo build --release --quiet

work=$(mktemp -d /tmp/lobe-slurm.XXXXXX)
host=$(hostname -s)
cpus=$(nproc)
memory=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge /var/lib/munge /var/log/munge /etc/munge
cat >/etc/slurm/slurm.conf <<CONF
# Written by lobe's cluster/slurm-test.sh: one node, localhost, root, no cgroups.
ClusterName=lobe-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=lobe Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
[[ -f /etc/munge/munge.key ]] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
chmod 0400 /etc/munge/munge.key
chmod 0700 /etc/munge

stop() {
    scontrol shutdown >/dev/null 2>&1 || true
    sleep 1
    pkill -x slurmd 2>/dev/null || true
    pkill -x slurmctld 2>/dev/null || true
    pkill -x munged 2>/dev/null || true
}
trap stop EXIT
stop
runuser -u munge -- munged
slurmctld -i
slurmd
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
    sleep 1
done
sinfo

echo "one render for comparison"
target/release/lobe render "$scene" --spp "$spp" "${flags[@]}" -o "$work/single.exr"

echo "the same as a job array of $tasks parts and a dependent merge"
root=$PWD
ids=$(cd "$work" && LOBE="$root/target/release/lobe" bash "$root/cluster/submit-slurm.sh" \
    "$root/$scene" "$spp" "$tasks" "$work/merged.exr" "${flags[@]}")
read -r array merge <<<"$ids"
echo "array job $array, merge job $merge"
for _ in $(seq 600); do
    [[ -z $(squeue -h -j "$array,$merge" 2>/dev/null) ]] && break
    # A failed part leaves the merge pending forever (DependencyNeverSatisfied).
    if squeue -h -j "$merge" -o %r 2>/dev/null | grep -q DependencyNeverSatisfied; then
        cat "$work"/lobe-*.log >&2
        echo "FAIL: a part failed" >&2
        exit 1
    fi
    sleep 1
done
cat "$work"/lobe-*.log
if ! cmp "$work/single.exr" "$work/merged.exr"; then
    echo "FAIL: the merged image differs from the single render" >&2
    exit 1
fi
echo "PASS: $tasks parts merged by Slurm are bit-identical to one render ($(($(date +%s) - start)) s)"
rm -rf "$work"
