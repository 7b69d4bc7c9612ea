#!/usr/bin/env bash
# Stop what `slurm_up.sh DIR` started (by its pid files; SIGKILL after 10 s), and munged only if
# slurm_up.sh started it.
D=${1:?usage: slurm_down.sh DIR}
pids=("$D/slurmd.pid" "$D/slurmctld.pid")
[ -f "$D/munged.ours" ] && pids+=(/run/munge/munged.pid)
for f in "${pids[@]}"; do
    [ -f "$f" ] || continue
    p=$(cat "$f")
    kill "$p" 2>/dev/null || continue
    for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
done
