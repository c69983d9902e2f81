# Builds the native wheel-law plugin (agv_mj/native/wheel_law.c) against the
# headers and libmujoco.so.<version> shipped in the installed mujoco wheel,
# and the compiled analytic engine (agv_mj/native/analytic.c).
cmake_minimum_required(VERSION 3.18)
project(agv_mj_native LANGUAGES C)

find_package(Python COMPONENTS Interpreter REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import mujoco, os; print(os.path.dirname(mujoco.__file__)); print(mujoco.__version__)"
  OUTPUT_VARIABLE MUJOCO_INFO OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE MUJOCO_FOUND)
if(NOT MUJOCO_FOUND EQUAL 0)
  message(FATAL_ERROR "agv-mj: the build needs the mujoco Python package (pinned in pyproject.toml) to find its headers and library")
endif()
string(REPLACE "\n" ";" MUJOCO_INFO "${MUJOCO_INFO}")
list(GET MUJOCO_INFO 0 MUJOCO_DIR)
list(GET MUJOCO_INFO 1 MUJOCO_VERSION)
set(MUJOCO_LIB "${MUJOCO_DIR}/libmujoco.so.${MUJOCO_VERSION}")
if(NOT EXISTS "${MUJOCO_LIB}")
  message(FATAL_ERROR "agv-mj: ${MUJOCO_LIB} not found in the mujoco wheel")
endif()
message(STATUS "agv-mj: building against ${MUJOCO_LIB}")

add_library(agv_mj_wheel_law SHARED agv_mj/native/wheel_law.c)
target_include_directories(agv_mj_wheel_law PRIVATE "${MUJOCO_DIR}/include")
target_link_libraries(agv_mj_wheel_law PRIVATE "${MUJOCO_LIB}" m)
target_compile_options(agv_mj_wheel_law PRIVATE -O2 -Wall -Wextra)
# libmujoco is found by its soname among the libraries Python's mujoco has loaded;
# the rpath also finds it in site-packages/mujoco next to site-packages/agv_mj.
set_target_properties(agv_mj_wheel_law PROPERTIES
  C_VISIBILITY_PRESET hidden
  BUILD_RPATH "${MUJOCO_DIR}"
  INSTALL_RPATH "$ORIGIN/../../mujoco")

# The compiled analytic engine (agv_mj/native/analytic.c): plain C and libm,
# loaded with ctypes by agv_mj/analytic/compiled.py.
# With it the path-tracking controller (agv_mj/native/control.c) and its closed loop.
add_library(agv_mj_analytic SHARED agv_mj/native/analytic.c agv_mj/native/control.c)
target_link_libraries(agv_mj_analytic PRIVATE m)
target_compile_options(agv_mj_analytic PRIVATE -O2 -Wall -Wextra -ffp-contract=off)

# The loops on MuJoCo's data in C: the closed loop (agv_mj/native/track_mujoco.c,
# the same model and controller sources; loaded with ctypes by
# agv_mj/control/native.py) and the open loop (agv_mj/native/run_mujoco.c,
# agv_mj/mujoco/native_run.py), both with MuJoCo's profiler timers off (quiet_timers.c). Only
# agv_track_mujoco, agv_run_mujoco and agv_timers_off / agv_timers_on are exported.
add_library(agv_mj_track SHARED agv_mj/native/analytic.c agv_mj/native/control.c agv_mj/native/track_mujoco.c agv_mj/native/run_mujoco.c
  agv_mj/native/quiet_timers.c)
target_include_directories(agv_mj_track PRIVATE "${MUJOCO_DIR}/include")
find_package(Threads REQUIRED)  # quiet_timers.c: a lock around MuJoCo's global clock callback
target_link_libraries(agv_mj_track PRIVATE "${MUJOCO_LIB}" m Threads::Threads)
target_compile_options(agv_mj_track PRIVATE -O2 -Wall -Wextra -ffp-contract=off)
set_target_properties(agv_mj_track PROPERTIES
  C_VISIBILITY_PRESET hidden
  BUILD_RPATH "${MUJOCO_DIR}"
  INSTALL_RPATH "$ORIGIN/../../mujoco")

install(TARGETS agv_mj_wheel_law agv_mj_analytic agv_mj_track LIBRARY DESTINATION agv_mj/_native)
# The mujoco version the plugin links: agv_mj.mujoco.plugin checks it before loading.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/mujoco_version.txt" "${MUJOCO_VERSION}\n")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/mujoco_version.txt" DESTINATION agv_mj/_native)
# The shipped vehicles, cases, paths and sweeps as package data (agv_mj.formats.shipped).
foreach(kind models compare paths sweeps)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${kind}")
    install(DIRECTORY "${kind}/" DESTINATION "agv_mj/data/${kind}" FILES_MATCHING PATTERN "*.toml" PATTERN "*.md")
  endif()
endforeach()
