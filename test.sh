#!/usr/bin/env bash
# aru's whole test suite (the README's test command): the Rust workspace, then the Python
# package built from this tree into its own virtual environment and tested with pytest.
#
# Everything it installs stays inside the clone, under target/: the virtual environments
# (target/py-test, and target/py-oldest at the oldest numpy and Gymnasium that
# python/pyproject.toml declares: python/requirements-oldest.txt), the wheel (target/wheels)
# and pip's cache (target/pip-cache). The Python dependencies (PyPI's torch among them, large)
# install in the background while cargo builds and tests; `pip wheel ./python` then builds the
# abi3 wheel once with maturin in the same target directory (what cargo test built is reused,
# except aru-mimo and the crates above it, which the wheel builds without aru-mimo's `mlp`
# feature, so without candle), and both environments install that file. Every test runs in target/py-test;
# those that need no Stable-Baselines3 (not marked `sb3`) run again in target/py-oldest. A
# pytest run that fails or collects no test fails the script.
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
# Cargo's target directory (the aru binary the CLI-equality tests run, the wheel's build).
target_dir=${CARGO_TARGET_DIR:-$root/target}
venv=$root/target/py-test
oldest=$root/target/py-oldest
wheels=$root/target/wheels
python=${ARU_PYTHON:-python3}
export PIP_CACHE_DIR=$root/target/pip-cache PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_PROGRESS_BAR=off
mkdir -p "$root/target"

deps_log=$root/target/py-test-deps.log
(
  set -e
  if [ ! -x "$venv/bin/python" ]; then "$python" -m venv "$venv"; fi
  "$venv/bin/python" -m pip install -q -r python/requirements-test.txt
  if [ ! -x "$oldest/bin/python" ]; then "$python" -m venv "$oldest"; fi
  "$oldest/bin/python" -m pip install -q -r python/requirements-oldest.txt
) > "$deps_log" 2>&1 &
deps=$!

echo "== cargo test --workspace --release"
if ! cargo test --workspace --release; then
  kill "$deps" 2>/dev/null || true
  exit 1
fi

echo "== python: target/py-test (python/requirements-test.txt), target/py-oldest (python/requirements-oldest.txt)"
if ! wait "$deps"; then
  cat "$deps_log" >&2
  echo "error: could not install the Python test environments (log above)" >&2
  exit 1
fi

echo "== pip wheel ./python"
rm -rf "$wheels"
"$venv/bin/python" -m pip wheel -q --no-deps -w "$wheels" ./python
wheel=$(echo "$wheels"/aru-*.whl)
"$venv/bin/python" -m pip install -q --force-reinstall --no-deps "$wheel"
"$oldest/bin/python" -m pip install -q --force-reinstall --no-deps "$wheel"

# pytest in environment $1 with the remaining arguments; exit 5 (no test collected) fails.
run_pytest() {
  local env=$1
  shift
  set +e
  ARU_BIN=$target_dir/release/aru "$env/bin/python" -m pytest python/tests -p no:cacheprovider -q "$@"
  local status=$?
  set -e
  if [ "$status" -eq 5 ]; then
    echo "error: pytest collected no tests" >&2
    return 1
  fi
  return "$status"
}

echo "== pytest python/tests"
run_pytest "$venv"

versions=$("$oldest/bin/python" -c 'import gymnasium, numpy; print(f"numpy {numpy.__version__}, gymnasium {gymnasium.__version__}")')
echo "== pytest python/tests -m 'not sb3' in target/py-oldest ($versions)"
start=$SECONDS
run_pytest "$oldest" -m "not sb3"
echo "== oldest versions passed in $((SECONDS - start)) s"
