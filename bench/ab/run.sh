#!/usr/bin/env bash
# In-process A/B: one simulated second of case (b) (the criterion bench's setting) and one RHS,
# on the working tree's ankle-core and on the one of commit BASE, interleaved call by call so
# that the shared machine's speed swings (up to 2x within minutes) hit both sides alike.
# Reports each side's median and the median of the per-pair ratios new/base.
#   bench/ab/run.sh [BASE=HEAD~1] [ROUNDS=300] [osim]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
base_rev="${1:-HEAD~1}"
rounds="${2:-300}"
wt="$root/target/ab-base"
git -C "$root" worktree remove --force "$wt" 2>/dev/null || rm -rf "$wt"
git -C "$root" worktree prune
git -C "$root" worktree add --detach -q "$wt" "$base_rev"
# Two packages named ankle-core may link together only with different versions.
sed -i '0,/^version = "[^"]*"/s//version = "0.0.1-base"/' "$wt/Cargo.toml"
cargo build --release --quiet --manifest-path "$root/bench/ab/Cargo.toml" \
    --target-dir "$root/target/ab"
"$root/target/ab/release/ankle-ab" "$rounds" "${@:3}"
git -C "$root" worktree remove --force "$wt"
