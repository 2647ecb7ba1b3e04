#!/usr/bin/env bash
# Set up (first run only) and run the whole test suite, a worker per core (pytest-xdist; about 15–20 min on the
# 2-core machine, ~2.5 min of first set-up included, bench/results/tests.md). Extra arguments go to pytest
# (e.g. -n 0 for one process, -m physics for the tests that start no ROS process).
set -e
cd "$(dirname "$0")"
. scripts/setup.sh
exec python -m pytest -q -n auto --dist worksteal --durations=25 "$@" test
