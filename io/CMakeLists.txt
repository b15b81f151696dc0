# ins_io: file formats (PLY/OBJ, OpenEXR, Draco, glTF, skinned glTF, BVH) behind one C
# header, ins_io.h.
add_library(ins_io STATIC
  error.c
  memory.c
  atomic_file.c
  read_file.c
  exr_image.c
  png_image.c
  jpeg_image.c
  mesh_precheck.c
  mesh_openmesh.cpp
  mesh_clean.cpp
  draco_mesh.cpp
  gltf_probe.cpp
  skeleton.c
  weld.c
  bvh.c
  poses_json.c
  gltf_nodes.cpp
  gltf_skin.cpp
  gltf_read_mesh.cpp
  gltf_write.c
)
target_include_directories(ins_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(ins_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Order matters: ins::gltf before ins::draco (libdraco exports a second copy of
# tinygltf's symbols; the first library on the link line wins). gltf_probe.cpp
# checks this at run time.
target_link_libraries(ins_io PRIVATE
  ins_util
  ins::openmesh
  ins::openexr
  ins::jansson
  ins::png
  ins::jpeg
  ins::gltf
  ins::draco
  ${CMAKE_DL_LIBS}
  m
)
add_library(ins::io ALIAS ins_io)
# mesh_clean.cpp's decimater needs OpenMesh's Tools library (same Debian package as
# OpenMeshCore, libopenmesh-dev).
if(NOT TARGET OpenMeshTools)
  ins_missing("OpenMesh's OpenMeshTools (CMake config)" libopenmesh-dev)
endif()
target_link_libraries(ins_io PRIVATE OpenMeshTools)
# OpenMesh's VectorT has an empty default constructor by design; gcc 12 then warns
# inside OpenMesh's own templates, which we cannot change.
set_source_files_properties(mesh_openmesh.cpp mesh_clean.cpp PROPERTIES
  COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
