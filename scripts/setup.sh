#!/usr/bin/env bash
# Idempotent set-up on a fresh machine: a virtual environment in .venv with the CPU
# build of torch and macmujoco (editable, with the test extras, which include Ray for
# `macmujoco sweep --launcher ray` and its tests, and the benchmarl extra: TorchRL and
# BenchMARL pinned beside torch 2.13.0, for macmujoco.integrations and its tests). Safe to
# run repeatedly.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
# CPU build first: a bare `torch` requirement would pull a multi-GB CUDA build.
.venv/bin/python -m pip install --quiet torch==2.13.0
.venv/bin/python -m pip install --quiet -e ".[test,benchmarl]"
