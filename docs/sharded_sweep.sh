#!/bin/bash
# A sample SLURM array job: one sweep of pi_J(alpha) cut into 16 shards.
# Submit with `sbatch docs/sharded_sweep.sh`; resubmitting a failed task resumes it.
# Afterwards merge (on any machine that sees the files):
#   cargo run --release --features serde --example sharded_sweep -- --merge results/shard-*.jsonl
#SBATCH --job-name=arching-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
set -euo pipefail
mkdir -p results
# Use the same --points, --steps and --seed for every shard and for the merge.
cargo run --release --features serde --example sharded_sweep -- \
    --shard "${SLURM_ARRAY_TASK_ID}/16" \
    --out "results/shard-${SLURM_ARRAY_TASK_ID}.jsonl" \
    --points 48 --steps 1000000 --seed 1998

# Without SLURM, on one machine with GNU parallel:
#   parallel cargo run --release --features serde --example sharded_sweep -- \
#       --shard {}/4 --out results/shard-{}.jsonl ::: 0 1 2 3
