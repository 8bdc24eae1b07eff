#!/usr/bin/env bash
# In-process A/B: one simulated second of case (b) (the criterion bench's setting) and one RHS,
# on the working tree's ankle-core and on the one of commit BASE, interleaved call by call so
# that the shared machine's speed swings (up to 2x within minutes) hit both sides alike.
# Reports each side's median and the median of the per-pair ratios new/base, per process, and
# the median ratio over PROCS processes: a process's layout in memory (address-space
# randomisation) moves one side by up to 10 % on some CPUs, the same binary alike every time.
#   bench/ab/run.sh [BASE=HEAD~1] [ROUNDS=300] [PROCS=7] [osim] [warm]
# (`warm`: each timed call right after an untimed one of the same side, as in criterion's
# loop; without it, right after the other side's, i.e. with colder caches.)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
base_rev="${1:-HEAD~1}"
rounds="${2:-300}"
procs="${3:-7}"
wt="$root/target/ab-base"
git -C "$root" worktree remove --force "$wt" 2>/dev/null || rm -rf "$wt"
git -C "$root" worktree prune
git -C "$root" worktree add --detach -q "$wt" "$base_rev"
# Two packages named ankle-core may link together only with different versions.
sed -i '0,/^version = "[^"]*"/s//version = "0.0.1-base"/' "$wt/Cargo.toml"
cargo build --release --quiet --manifest-path "$root/bench/ab/Cargo.toml" \
    --target-dir "$root/target/ab"
for _ in $(seq "$procs"); do
    "$root/target/ab/release/ankle-ab" "$rounds" "${@:4}"
done | tee "$root/target/ab/last.txt"
for k in "case b:" "rhs:"; do
    grep "^$k" "$root/target/ab/last.txt" | awk '{ print $NF }' | sort -g |
        awk -v k="$k" '{ v[NR] = $1 } END { m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
            printf "%-7s new/base median over %d processes %.4f (range %.4f-%.4f)\n", k, NR, m, v[1], v[NR] }'
done
git -C "$root" worktree remove --force "$wt"
