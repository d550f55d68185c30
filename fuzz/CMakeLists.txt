# libFuzzer harnesses of hood_cloth's loaders, built with clang by scripts/build_fuzz.sh. A project
# of its own: each harness compiles only the sources of the concerns it needs (no libtorch, no
# roscpp runtime), instrumented with AddressSanitizer and UndefinedBehaviorSanitizer.
cmake_minimum_required(VERSION 3.16)
project(hood_cloth_fuzz CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzzers need clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++")
endif()
get_filename_component(HOOD_SOURCE_DIR ${PROJECT_SOURCE_DIR}/.. ABSOLUTE)

find_package(Eigen3 REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(ROSTIME_LIBRARY rostime REQUIRED)
find_library(ROSCPP_SERIALIZATION_LIBRARY roscpp_serialization REQUIRED)

set(HOOD_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
add_compile_options(-g -O1 ${HOOD_SANITIZERS})
add_link_options(${HOOD_SANITIZERS})
# As in the main build: warnings are errors on our code; third-party headers are SYSTEM.
set(HOOD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror)

# The ROS messages of hood_cloth, generated as catkin would (gencpp), for the message harness.
set(HOOD_MSG_INCLUDE ${CMAKE_BINARY_DIR}/msg_include)
set(HOOD_BODY_MESH_H ${HOOD_MSG_INCLUDE}/hood_cloth/BodyMesh.h)
add_custom_command(
  OUTPUT ${HOOD_BODY_MESH_H}
  COMMAND /usr/bin/python3 /usr/lib/gencpp/gen_cpp.py ${HOOD_SOURCE_DIR}/msg/BodyMesh.msg
          -Ihood_cloth:${HOOD_SOURCE_DIR}/msg -Istd_msgs:/usr/share/std_msgs/msg
          -Igeometry_msgs:/usr/share/geometry_msgs/msg -p hood_cloth
          -o ${HOOD_MSG_INCLUDE}/hood_cloth -e /usr/share/gencpp
  DEPENDS ${HOOD_SOURCE_DIR}/msg/BodyMesh.msg
  COMMENT "gencpp: hood_cloth/BodyMesh.h")
add_custom_target(hood_fuzz_msgs DEPENDS ${HOOD_BODY_MESH_H})

# One static library per concern of src/, instrumented for coverage (the fuzzer's runtime is
# linked by the harnesses).
function(hood_fuzz_concern name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;SYSTEM_INCLUDES" ${ARGN})
  if(ARG_SOURCES)
    set(sources)
    foreach(s ${ARG_SOURCES})
      list(APPEND sources ${HOOD_SOURCE_DIR}/src/${name}/${s})
    endforeach()
  else()
    file(GLOB sources CONFIGURE_DEPENDS ${HOOD_SOURCE_DIR}/src/${name}/*.cpp)
  endif()
  add_library(hood_${name} STATIC ${sources})
  target_compile_options(hood_${name} PRIVATE ${HOOD_WARNINGS} -fsanitize=fuzzer-no-link)
  target_include_directories(hood_${name} PUBLIC ${HOOD_SOURCE_DIR}/include)
  target_include_directories(hood_${name} SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR} ${ARG_SYSTEM_INCLUDES})
  target_link_libraries(hood_${name} PUBLIC ${ARG_DEPS} fmt::fmt Threads::Threads)
endfunction()

hood_fuzz_concern(mesh DEPS assimp::assimp nlohmann_json::nlohmann_json)
hood_fuzz_concern(spatial DEPS hood_mesh)
hood_fuzz_concern(body DEPS hood_mesh hood_spatial urdfdom::urdfdom_model yaml-cpp)
hood_fuzz_concern(physics DEPS hood_mesh hood_spatial ${CHOLMOD_LIBRARY}
  SYSTEM_INCLUDES ${CHOLMOD_INCLUDE_DIR})
hood_fuzz_concern(model SOURCES safetensors.cpp model_file.cpp network_config.cpp normalizer.cpp
                                schedule.cpp
  DEPS nlohmann_json::nlohmann_json)
hood_fuzz_concern(sim SOURCES scene_config.cpp DEPS hood_body hood_physics yaml-cpp)
hood_fuzz_concern(ros SOURCES body_input.cpp DEPS hood_body ${ROSTIME_LIBRARY}
  ${ROSCPP_SERIALIZATION_LIBRARY} SYSTEM_INCLUDES /usr/include ${HOOD_MSG_INCLUDE})
add_dependencies(hood_ros hood_fuzz_msgs)

# fuzz_<target>.cpp -> the harness fuzz_<target>.
function(hood_fuzzer target)
  add_executable(fuzz_${target} ${PROJECT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_compile_options(fuzz_${target} PRIVATE ${HOOD_WARNINGS})
  target_compile_definitions(fuzz_${target} PRIVATE HOOD_SOURCE_DIR="${HOOD_SOURCE_DIR}")
  target_link_libraries(fuzz_${target} PRIVATE ${ARGN} -fsanitize=fuzzer)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endfunction()
hood_fuzzer(mesh hood_mesh)
hood_fuzzer(urdf hood_body)
hood_fuzzer(safetensors hood_model)
hood_fuzzer(scene hood_sim)
hood_fuzzer(body_input hood_ros)

# Writes the committed seed corpora that need the project's own writers (not a harness).
add_executable(make_fuzz_seeds ${PROJECT_SOURCE_DIR}/make_fuzz_seeds.cpp)
target_compile_options(make_fuzz_seeds PRIVATE ${HOOD_WARNINGS})
target_link_libraries(make_fuzz_seeds PRIVATE hood_model hood_mesh -fsanitize=fuzzer-no-link)
target_include_directories(make_fuzz_seeds PRIVATE ${HOOD_SOURCE_DIR}/test/common)
