# ins_texprop: the canonical mesh reposed per frame, motions, export to files, and the
# browser viewer (README.md).
add_library(ins_texprop STATIC texprop.c motion.c export.c rig.c rig_weights.c viewer.c)
target_include_directories(ins_texprop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ins_texprop PUBLIC ins ins_io PRIVATE ins_synth ins_train ins::openmp ins::jansson m)
# three.js for --viewer: `npm ci --prefix tools/viewer` (scripts/install-deps.sh) puts it here.
target_compile_definitions(ins_texprop PRIVATE
  INS_THREE_DEFAULT_DIR="${PROJECT_SOURCE_DIR}/tools/viewer/node_modules/three")

# The viewer page, built in as a C array (rewritten only when the template changes).
set(ins_viewer_template ${PROJECT_SOURCE_DIR}/tools/viewer/viewer.html)
file(READ ${ins_viewer_template} ins_viewer_hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," ins_viewer_bytes "${ins_viewer_hex}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/viewer_template.h.new
     "/* Generated from tools/viewer/viewer.html by texprop/CMakeLists.txt. */\n"
     "static const unsigned char viewer_template[] = {${ins_viewer_bytes}0x00};\n")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/viewer_template.h.new
               ${CMAKE_CURRENT_BINARY_DIR}/viewer_template.h COPYONLY)

set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${ins_viewer_template})
