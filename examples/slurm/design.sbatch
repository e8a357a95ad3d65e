#!/bin/bash
# A design session on a Slurm cluster: rank 0 asks the model and writes the
# session folder; the other ranks train the candidates. Submit with
#   sbatch examples/slurm/design.sbatch
# Requeued after a node failure (or resubmitted by hand), the job resumes the
# session: only the trainings that were in flight run again.
#
# P ranks x T threads each: here 16 candidates per round on 8 nodes of 2
# ranks, 2 threads per rank (a rank per 2 cores). P above K (--samples)
# leaves ranks idle; K a multiple of P keeps every rank busy each round.
#SBATCH --job-name=rewardc-design
#SBATCH --nodes=8
#SBATCH --ntasks-per-node=2
#SBATCH --cpus-per-task=2
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --output=rewardc-design-%j.log
set -euo pipefail

# The session folder lives on rank 0's node only; no shared file system is
# needed, but the requeued job must find it again: use a path that survives
# (the submit directory, a home directory), and the same build and tasks/ on
# every node.
SESSION=${SESSION:-$SLURM_SUBMIT_DIR/sessions/hovering}
REWARDC=${REWARDC:-$SLURM_SUBMIT_DIR/build/rewardc}
# The key's variable is read by rank 0 only; name it, never write it here.
export OPENAI_API_KEY

if [ -f "$SESSION/session.json" ]; then
  args=(design --resume "$SESSION")
else
  args=(design --task quadcopter/hovering --llm openai:gpt-4o --samples 16 --iterations 5
        --threads "$SLURM_CPUS_PER_TASK" --out "$SESSION")
fi
# srun starts one rewardc per task (Open MPI built with PMIx/Slurm support);
# `mpirun "$REWARDC" ...` inside the allocation works as well.
srun --kill-on-bad-exit=1 "$REWARDC" "${args[@]}"
