# Sourced by the MPI tests: skips (exit 77) without mpirun or an ins built with MPI, and
# defines `ranks N CMD...` (mpirun -np N, oversubscribed: the CI machine has 2 cores).
# usage: . mpi_env.sh INS
command -v mpirun >/dev/null || { echo "mpi: no mpirun (apt-get install openmpi-bin): skipped"; exit 77; }
"$1" --version | grep -q "MPI: built in" || { echo "mpi: ins is built without MPI: skipped"; exit 77; }
if [ "$(id -u)" = 0 ]; then # Open MPI refuses root unless told twice
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
export OMP_NUM_THREADS=1 # one thread a rank; the 1-process references use the same
# Open MPI keeps some allocations to process exit: under ASan, LeakSanitizer is told which
# (its libraries only, lsan.supp); nothing of ins is suppressed. For the suppressions to
# see whose they are, the stacks must be whole (the slow unwinder: Open MPI's libraries
# have no frame pointers) and its plugins stay loaded (no dlclose at MPI_Finalize).
export LSAN_OPTIONS="suppressions=$(dirname "${BASH_SOURCE[0]}")/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}fast_unwind_on_malloc=0"
export OMPI_MCA_mca_base_component_disable_dlclose=1
ranks() {
  local n=$1
  shift
  mpirun -np "$n" --oversubscribe --bind-to none "$@"
}
