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

# Gathering split work's results (ins_dist_gather.h): libins's exchange only, no MPI, so
# libraries such as metrics/ link it and run alike under any launcher.
add_library(ins_dist_gather STATIC dist_gather.c)
target_link_libraries(ins_dist_gather PUBLIC ins)
target_include_directories(ins_dist_gather PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(ins_dist_gather PROPERTIES POSITION_INDEPENDENT_CODE ON)
