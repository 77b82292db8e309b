#!/bin/bash
# shaker <VERSION> job: point gamma-40 of workflow t
#SBATCH --job-name=shaker-t-gamma-40
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=1
#SBATCH --time=2-00:00:00
#SBATCH --partition=compute
#SBATCH --account=granular-lab
#SBATCH --output=slurm-%j.out
set -euo pipefail
cd '<ROOT>/ws/points/gamma-40'
mkdir -p .state
echo "$SLURM_JOB_ID $(cat /proc/sys/kernel/hostname) $$" > .state/run.slurm-node
export SHAKER_MPIRUN=srun
exec '/opt/shaker/bin/shaker' make --point-lock '<ROOT>/wf.toml' 'gamma-40'
