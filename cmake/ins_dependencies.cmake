# Finds every third-party library up front and exposes each as one INTERFACE target,
# ins::<name>, so the rest of the tree links names that do not depend on how the
# library was found. A missing library stops the configure with the Debian package
# to install (scripts/install-deps.sh installs them all).

find_package(PkgConfig)

# ins_add_dependency(NAME LIBS...): the target ins::NAME, linking LIBS.
function(ins_add_dependency name)
  add_library(ins_dep_${name} INTERFACE)
  target_link_libraries(ins_dep_${name} INTERFACE ${ARGN})
  add_library(ins::${name} ALIAS ins_dep_${name})
endfunction()

# ins_missing(WHAT DEBIAN_PACKAGE): stop with a message that says what to install.
function(ins_missing what package)
  message(FATAL_ERROR "ins: ${what} not found. Install the Debian package '${package}' "
                      "(as root: bash scripts/install-deps.sh).")
endfunction()

# ins_pkg_config(VAR MODULE PACKAGE): pkg-config MODULE as PkgConfig::VAR, or stop.
macro(ins_pkg_config var module package)
  if(NOT PKG_CONFIG_FOUND)
    ins_missing("pkg-config (needed to find ${module})" pkg-config)
  endif()
  pkg_check_modules(${var} QUIET IMPORTED_TARGET ${module})
  if(NOT ${var}_FOUND)
    ins_missing("${module} (pkg-config module)" ${package})
  endif()
endmacro()

# --- OpenMP (C): gcc's own libgomp, no extra package.
find_package(OpenMP COMPONENTS C)
if(NOT OpenMP_C_FOUND)
  ins_missing("OpenMP for C" "build-essential (gcc's libgomp)")
endif()
ins_add_dependency(openmp OpenMP::OpenMP_C)

# --- OpenBLAS: pkg-config first, else Debian's CMake config (plain variables).
if(PKG_CONFIG_FOUND)
  pkg_check_modules(INS_OPENBLAS QUIET IMPORTED_TARGET openblas)
endif()
if(INS_OPENBLAS_FOUND)
  set(ins_blas_libs PkgConfig::INS_OPENBLAS)
  set(ins_blas_includes "")
else()
  find_package(OpenBLAS CONFIG QUIET)
  if(NOT OpenBLAS_FOUND)
    ins_missing("OpenBLAS" libopenblas-dev)
  endif()
  set(ins_blas_libs ${OpenBLAS_LIBRARIES})
  set(ins_blas_includes ${OpenBLAS_INCLUDE_DIRS})
endif()
ins_add_dependency(blas ${ins_blas_libs})
target_include_directories(ins_dep_blas SYSTEM INTERFACE ${ins_blas_includes})
# The C code calls these three; a BLAS without them (e.g. plain netlib) is not enough.
# (try_compile sees imported targets and plain paths, not our ins:: aliases.)
include(CheckSymbolExists)
set(CMAKE_REQUIRED_LIBRARIES ${ins_blas_libs})
set(CMAKE_REQUIRED_INCLUDES ${ins_blas_includes})
set(CMAKE_REQUIRED_QUIET ON)
foreach(sym IN ITEMS cblas_sgemm cblas_dgemm openblas_set_num_threads)
  check_symbol_exists(${sym} cblas.h INS_HAVE_${sym})
  if(NOT INS_HAVE_${sym})
    ins_missing("${sym} (cblas.h from OpenBLAS)" libopenblas-dev)
  endif()
endforeach()
unset(CMAKE_REQUIRED_LIBRARIES)
unset(CMAKE_REQUIRED_INCLUDES)
unset(CMAKE_REQUIRED_QUIET)

# --- Check (unit tests): pkg-config only; Debian ships no CMake config for it.
ins_pkg_config(INS_CHECK check check)
ins_add_dependency(check PkgConfig::INS_CHECK)

# --- jansson, zlib, libpng.
ins_pkg_config(INS_JANSSON jansson libjansson-dev)
ins_add_dependency(jansson PkgConfig::INS_JANSSON)

find_package(ZLIB QUIET)
if(NOT ZLIB_FOUND)
  ins_missing("zlib" zlib1g-dev)
endif()
ins_add_dependency(zlib ZLIB::ZLIB)

find_package(PNG QUIET)
if(NOT PNG_FOUND)
  ins_missing("libpng" libpng-dev)
endif()
ins_add_dependency(png PNG::PNG)

# --- cairo (figures: lines, text through its FreeType backend) and fontconfig (finding
# the figure font, DejaVu Sans, package fonts-dejavu-core, needed at run time only).
ins_pkg_config(INS_CAIRO cairo libcairo2-dev)
ins_pkg_config(INS_CAIRO_FT cairo-ft libcairo2-dev)
ins_pkg_config(INS_FONTCONFIG fontconfig libfontconfig-dev)
find_package(Threads REQUIRED)
ins_add_dependency(cairo PkgConfig::INS_CAIRO PkgConfig::INS_CAIRO_FT PkgConfig::INS_FONTCONFIG Threads::Threads)

find_package(JPEG QUIET)
if(NOT JPEG_FOUND)
  ins_missing("libjpeg" libjpeg-dev)
endif()
ins_add_dependency(jpeg JPEG::JPEG)

# --- TinyGLTF: Debian builds it as a shared library (libtinygltf.so, with its own
# stb_image and JSON inside), so we link that and define TINYGLTF_IMPLEMENTATION
# nowhere. Trap: Debian's libdraco.so also exports a copy of tinygltf's (and stb's)
# symbols. The dynamic linker takes the first library on the link line that defines
# a symbol, so every target must link ins::gltf BEFORE ins::draco; io/gltf_probe.cpp
# checks this at run time. Never call Draco's own glTF reader or writer.
find_package(TinyGLTF CONFIG QUIET)
if(NOT TinyGLTF_FOUND)
  ins_missing("TinyGLTF (CMake config)" libtinygltf-dev)
endif()
ins_add_dependency(gltf TinyGLTF::TinyGLTF)

# --- Draco, whose public headers include Eigen.
find_package(Eigen3 CONFIG QUIET)
if(NOT Eigen3_FOUND)
  ins_missing("Eigen3 (needed by Draco's headers)" libeigen3-dev)
endif()
find_package(draco CONFIG QUIET)
if(NOT draco_FOUND)
  ins_missing("Draco (CMake config)" libdraco-dev)
endif()
ins_add_dependency(draco draco::draco Eigen3::Eigen)

# --- OpenEXR 3 (we use its C API, OpenEXRCore).
find_package(OpenEXR 3 CONFIG QUIET)
if(NOT OpenEXR_FOUND)
  ins_missing("OpenEXR 3 (CMake config)" libopenexr-dev)
endif()
ins_add_dependency(openexr OpenEXR::OpenEXRCore)

# --- OpenMesh (its CMake config names the target OpenMeshCore, without a namespace).
find_package(OpenMesh CONFIG QUIET)
if(NOT OpenMesh_FOUND OR NOT TARGET OpenMeshCore)
  ins_missing("OpenMesh (CMake config)" libopenmesh-dev)
endif()
ins_add_dependency(openmesh OpenMeshCore)

# --- cmark-gfm (ins compare's report.html: report.md as HTML, with GitHub's tables); its
# pkg-config file links the extensions library, which is in a package of its own.
ins_pkg_config(INS_CMARK_GFM libcmark-gfm libcmark-gfm-dev)
find_path(INS_CMARK_GFM_EXTENSIONS_INCLUDE cmark-gfm-core-extensions.h)
find_library(INS_CMARK_GFM_EXTENSIONS_LIB cmark-gfm-extensions)
if(NOT INS_CMARK_GFM_EXTENSIONS_INCLUDE OR NOT INS_CMARK_GFM_EXTENSIONS_LIB)
  ins_missing("cmark-gfm's extensions (cmark-gfm-core-extensions.h)" libcmark-gfm-extensions-dev)
endif()
ins_add_dependency(cmark_gfm PkgConfig::INS_CMARK_GFM ${INS_CMARK_GFM_EXTENSIONS_LIB})
target_include_directories(ins_dep_cmark_gfm SYSTEM INTERFACE ${INS_CMARK_GFM_EXTENSIONS_INCLUDE})
