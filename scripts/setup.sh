#!/usr/bin/env sh
# Installs what a fresh machine lacks to build and test graspdb: libclang (qhull's build runs
# bindgen), python3 with venv (the Python client's test makes a fresh venv), the system C and
# C++ compilers (the C and C++ clients' examples), and the rustfmt/clippy components that CI
# uses. Safe to run again.
set -eu
pkgs=""
if ! ldconfig -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so'; then
  echo "setup: libclang-dev is missing (needed by the qhull crate's bindgen)"
  pkgs="$pkgs libclang-dev"
fi
if ! command -v python3 >/dev/null 2>&1; then
  echo "setup: python3 is missing (the Python client's test)"
  pkgs="$pkgs python3 python3-venv"
elif ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
  echo "setup: python3 venv/ensurepip is missing (the Python client's test)"
  pkgs="$pkgs python3-venv"
fi
command -v cc >/dev/null 2>&1 || { echo "setup: cc is missing (the C client)"; pkgs="$pkgs gcc"; }
command -v c++ >/dev/null 2>&1 || { echo "setup: c++ is missing (the C++ client)"; pkgs="$pkgs g++"; }
if [ -n "$pkgs" ]; then
  echo "setup: installing$pkgs"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get update -qq
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $pkgs
fi
if command -v rustup >/dev/null 2>&1; then
  rustup component list --installed 2>/dev/null | grep -q '^rustfmt' || rustup component add rustfmt
  rustup component list --installed 2>/dev/null | grep -q '^clippy' || rustup component add clippy
fi
# The single-node Slurm test (tests/it/slurm_array.rs) is opt-in: with GRASPDB_SLURM_TEST=1 it
# needs Debian's slurm-wlm and munge (and root, for SlurmUser=root).
if [ "${GRASPDB_SLURM_TEST:-0}" = 1 ]; then
  if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
    echo "setup: installing slurm-wlm and munge (GRASPDB_SLURM_TEST=1)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq slurm-wlm munge
  fi
fi
