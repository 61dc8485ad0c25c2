#!/usr/bin/env bash
# aru's whole test suite (the README's test command): the Rust workspace, then the Python
# package built from this tree into its own virtual environment and tested with pytest.
#
# Everything it installs stays inside the clone, under target/: the virtual environment
# (target/py-test) and pip's cache (target/pip-cache). The Python dependencies (PyPI's torch
# among them, large) install in the background while cargo builds and tests; `pip install
# ./python` then builds the abi3 wheel with maturin in the same target directory, so the
# workspace's crates are not compiled twice. A pytest run that collects no test fails.
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
# Cargo's target directory (the aru binary the CLI-equality tests run, the wheel's build).
target_dir=${CARGO_TARGET_DIR:-$root/target}
venv=$root/target/py-test
python=${ARU_PYTHON:-python3}
export PIP_CACHE_DIR=$root/target/pip-cache PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_PROGRESS_BAR=off
mkdir -p "$root/target"

deps_log=$root/target/py-test-deps.log
(
  set -e
  if [ ! -x "$venv/bin/python" ]; then "$python" -m venv "$venv"; fi
  "$venv/bin/python" -m pip install -q -r python/requirements-test.txt
) > "$deps_log" 2>&1 &
deps=$!

echo "== cargo test --workspace --release"
if ! cargo test --workspace --release; then
  kill "$deps" 2>/dev/null || true
  exit 1
fi

echo "== python: target/py-test with python/requirements-test.txt"
if ! wait "$deps"; then
  cat "$deps_log" >&2
  echo "error: could not install the Python test environment (log above)" >&2
  exit 1
fi

echo "== pip install ./python"
"$venv/bin/python" -m pip install -q --force-reinstall --no-deps ./python

echo "== pytest python/tests"
set +e
ARU_BIN=$target_dir/release/aru "$venv/bin/python" -m pytest python/tests -p no:cacheprovider -q
status=$?
set -e
if [ "$status" -eq 5 ]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit "$status"
