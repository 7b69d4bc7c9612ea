#!/bin/bash
# jamsweep job array for campaign "{name}" ({n_runs} runs in {n_tasks} tasks), written by
# `jamsweep submit`. Each task runs its deterministic shard of the grid and skips what is done;
# re-submitting the same script continues a campaign. It runs the config snapshot taken at
# submission, so editing the original cannot change the shards of a queued array. --max-wall
# leaves time to checkpoint before SLURM's kill; SIGTERM also checkpoints.
#SBATCH --job-name={job_name}
#SBATCH --array=0-{last_task}{throttle}
#SBATCH --time={time}
#SBATCH --mem={mem_mb}M
#SBATCH --cpus-per-task={cpus}
#SBATCH --chdir="{workdir}"
#SBATCH --output="{log_dir}/%x-%A_%a.out"
{extra}
export NUMBA_NUM_THREADS=1
exec {python} -m jamsweep.cli run {config} --shard "${{SLURM_ARRAY_TASK_ID}}/{n_tasks}" \
    --jobs {cpus} --max-wall {max_wall}s
