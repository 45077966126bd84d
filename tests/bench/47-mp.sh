#!/usr/bin/env bash
# The MP file's parser and the termination-condition evaluator (firmware/mp):
# ns and callgrind instructions per call (tests/mp/bench-mp.sh).
set -u
ROOT=${ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
exec bash "$ROOT/tests/mp/bench-mp.sh"
