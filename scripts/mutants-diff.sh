#!/usr/bin/env bash
# Mutation-tests the lines a change touches: cargo mutants --in-diff on `git diff BASE`.
#
#   scripts/mutants-diff.sh BASE [BUDGET_MINUTES]
#
# BASE is a commit (e.g. main, HEAD~3). Only the diff of the crates that hold the models and
# laws (kinematics, dynamics, fuzzy, smc, identify; their src/, not their tests) is mutated;
# each mutant runs the tests of the crate that owns it. (`--workspace` is needed: the
# repository's root is itself a package, and without it cargo mutants looks at that package
# only and finds nothing in the diff.) The whole run is bounded by
# BUDGET_MINUTES (default 30) and each mutant by MUTANT_TIMEOUT seconds (default 300); what
# did not finish inside the budget is listed as not run. Results: $MUTANTS_OUT/mutants.out/
# (MUTANTS_OUT defaults to target/mutants-diff in the repository; missed.txt, caught.txt,
# unviable.txt, timeout.txt, outcomes.json). cargo-mutants copies the tree to $TMPDIR and
# builds it in $CARGO_TARGET_DIR if set. The return-value guesses of nalgebra types
# (`Vector6::new()`, …, which do not compile) are left out, as in MUTANTS.md.
#
# Needs cargo-mutants (27.x: `cargo install cargo-mutants --version '^27' --locked`). On a
# 2-core machine a mutant takes 2–15 s (rebuild of the crate and its tests in release) once
# the copy is built (the first build of the copy: 1–5 min), so 30 min covers a change of a
# few hundred mutants.
set -euo pipefail
base=${1:?usage: scripts/mutants-diff.sh BASE [BUDGET_MINUTES]}
budget=${2:-30}
cd "$(git rev-parse --show-toplevel)"
diff=$(mktemp --suffix=.diff)
trap 'rm -f "$diff"' EXIT
git diff "$base" -- \
    crates/kinematics/src crates/dynamics/src crates/fuzzy/src crates/smc/src crates/identify/src \
    >"$diff"
if [ ! -s "$diff" ]; then
    echo "mutants-diff: no change to the model and law crates' src/ since $base; nothing to mutate"
    exit 0
fi
echo "mutants-diff: $(grep -c '^+[^+]' "$diff" || true) added lines since $base, budget ${budget} min"
out=${MUTANTS_OUT:-target/mutants-diff}
mkdir -p "$out"
exclude='Vector6::(new|from|from_iter)|Matrix6::|Vector3::|Matrix3::|Matrix4::|SMatrix::|SVector::|Vector4::'
status=0
timeout --signal=INT "${budget}m" nice -n 10 cargo mutants \
    --in-diff "$diff" \
    --workspace \
    --jobs 1 \
    --timeout "${MUTANT_TIMEOUT:-300}" \
    --profile release \
    --exclude-re "$exclude" \
    --output "$out" \
    --cargo-arg=-j1 || status=$?
case $status in
    0) echo "mutants-diff: every mutant caught (or unviable)" ;;
    2) echo "mutants-diff: some mutants MISSED, see $out/mutants.out/missed.txt" ;;
    3) echo "mutants-diff: some mutants timed out, see $out/mutants.out/timeout.txt" ;;
    124|130) echo "mutants-diff: the budget of ${budget} min ran out; $out/mutants.out/ has what ran" ;;
    *) echo "mutants-diff: cargo mutants exited $status" ;;
esac
exit $status
