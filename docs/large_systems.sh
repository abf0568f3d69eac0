#!/bin/bash
# A sample SLURM array job for the large-systems study (RESULTS.md, "The transition in
# large systems"): one task per large size and aspect ratio, each its own resumable
# sweep. Submit with `sbatch docs/large_systems.sh`; resubmitting a failed task resumes
# it (a finished point is never redone). Afterwards merge on any machine that sees the
# files:
#   cargo run --release --features serde --example large_systems -- --merge results/large-*.jsonl
#SBATCH --job-name=arching-large
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=12:00:00
set -euo pipefail
mkdir -p results
sizes=(250 500 1000 2000 250 500 1000 2000)
aspects=(1 1 1 1 3 3 3 3)
i=${SLURM_ARRAY_TASK_ID}
cargo run --release --features serde --example large_systems -- \
    --sizes "${sizes[$i]}" --aspects "${aspects[$i]}" \
    --out "results/large-${sizes[$i]}-${aspects[$i]}.jsonl"

# The small sizes (seconds to minutes each) in one run:
#   cargo run --release --features serde --example large_systems -- \
#       --sizes 10,20,30,60,120 --out results/large-small.jsonl
# Without SLURM, on one machine with GNU parallel (each run uses every core it gets):
#   parallel -j 2 cargo run --release --features serde --example large_systems -- \
#       --sizes {1} --aspects {2} --out results/large-{1}-{2}.jsonl ::: 250 500 1000 ::: 1 3
