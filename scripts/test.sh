#!/usr/bin/env bash
# Every test of the project: the Rust workspace, then the Python package `stewart` built,
# installed and tested against the command-line binary.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
# The property tests draw their cases from this seed, so a run (and CI) is reproducible; set
# another to explore other cases: PROPTEST_RNG_SEED=$RANDOM scripts/test.sh.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261218}"

# A Debian python3 refuses system-wide installs (PEP 668) unless told otherwise.
pip_install() {
  python3 -m pip install -q "$@" || python3 -m pip install -q --break-system-packages "$@"
}

cargo test --workspace --release

# `cargo test` built the binary the Python tests compare against (a separate
# `cargo build --bin stewart` would rebuild the crates with other features).
test -x "$CARGO_TARGET_DIR/release/stewart" || cargo build --release --bin stewart
python3 -c "import pytest, numpy" 2>/dev/null || pip_install pytest numpy
# stewart.distributed's tests start a local Ray.
python3 -c "import ray" 2>/dev/null || pip_install "ray==2.61.0"
# stewart.record's tests write .rrd with Rerun's SDK and read it back with its dataframe API.
python3 -c "import rerun.server, mcap" 2>/dev/null || pip_install "rerun-sdk[catalog]==0.46.1" mcap
pip_install ./crates/python
export STEWART_BIN="${STEWART_BIN:-$CARGO_TARGET_DIR/release/stewart}"
# Run from outside the source folder, so `import stewart` is the installed package.
set +e
(cd crates/python/tests && python3 -m pytest -q -p no:cacheprovider .)
code=$?
set -e
if [ "$code" -eq 5 ]; then
  echo "scripts/test.sh: pytest collected no test" >&2
  exit 1
fi
exit "$code"
