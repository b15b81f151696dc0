#!/bin/sh
# ctest driver of reference_pytorch: dump_query into a temporary directory, then the
# PyTorch reference on what it wrote: variant ins at the tiny and the small preset, variant
# snarf at the tiny one.
# usage: run_reference.sh DUMP_QUERY PYTHON SCRIPT_DIR
set -u
if [ $# -ne 3 ]; then
    echo "usage: run_reference.sh DUMP_QUERY PYTHON SCRIPT_DIR" >&2
    exit 2
fi
dump=$1 py=$2 dir=$3
# Not a skip: CI installs the packages, and a reference that does not run hides regressions.
if ! "$py" -c 'import torch, numpy' >/dev/null 2>&1; then
    echo "reference_pytorch: FAILED: '$py' cannot import torch and numpy." >&2
    echo "Install Debian's python3-torch and python3-numpy (scripts/install-deps.sh), or point" >&2
    echo "the CMake cache variable INS_REFERENCE_PYTHON at an interpreter that has them." >&2
    exit 1
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ins-reference.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
start=$(date +%s)
"$dump" "$tmp" || { echo "reference_pytorch: dump_query failed" >&2; exit 1; }
"$py" "$dir/ins_reference.py" "$tmp" tiny small snarf-tiny
rc=$?
echo "reference_pytorch: $(($(date +%s) - start)) s"
exit $rc
