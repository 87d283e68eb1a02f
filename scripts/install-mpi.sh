#!/usr/bin/env bash
# OpenMPI for a soak built with `--features mpi` (`mpirun -n N soak run SCENE --mpi`):
# the runtime (mpirun), the headers and libraries rsmpi links against, and the
# libclang its bindings are generated with. Debian and Ubuntu; elsewhere, install
# an MPI (OpenMPI or MPICH) and libclang with the system's package manager.
# The default build needs none of it.
set -euo pipefail
if command -v mpirun >/dev/null && command -v mpicc >/dev/null && ldconfig -p | grep -q libclang; then
    echo "MPI is installed: $(mpirun --version | head -n 1)"
    exit 0
fi
if ! command -v apt-get >/dev/null; then
    echo "no apt-get here: install OpenMPI (or MPICH) with its headers, and libclang, by hand" >&2
    exit 1
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q openmpi-bin libopenmpi-dev libclang-dev
mpirun --version | head -n 1
