# Several processes for the command line (ins_dist.h): MPI when found, else one process.
# libins itself never links MPI; it gets the exchange through ins_set_comm.
if(INS_MPI AND MPI_C_FOUND)
  add_library(ins_dist STATIC dist_mpi.c)
  target_link_libraries(ins_dist PUBLIC ins MPI::MPI_C)
  target_compile_definitions(ins_dist PUBLIC INS_HAVE_MPI)
else()
  add_library(ins_dist STATIC dist_alone.c)
  target_link_libraries(ins_dist PUBLIC ins)
endif()
target_include_directories(ins_dist PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
