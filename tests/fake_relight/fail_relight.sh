#!/usr/bin/env bash
# A relight that fails every command: exit 1, nothing written. Every harness must fail with it
# (tests/harness_fail_test.sh).
echo "fake relight: every command fails: $*" >&2
exit 1
