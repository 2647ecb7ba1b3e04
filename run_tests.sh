#!/usr/bin/env bash
# Set up (first run only) and run the whole test suite. Extra arguments go to pytest.
set -e
cd "$(dirname "$0")"
. scripts/setup.sh
exec python -m pytest -q "$@" test
