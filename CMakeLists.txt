cmake_minimum_required(VERSION 3.16)
project(hood_cloth CXX)

set(CMAKE_CXX_STANDARD 17)  # not 20: std_msgs/Header.h does not compile under C++20
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(HOOD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(HOOD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(catkin REQUIRED COMPONENTS
  roscpp roslib rosbag std_msgs geometry_msgs sensor_msgs visualization_msgs tf2 tf2_ros tf2_msgs tf2_eigen
  message_generation nodelet pluginlib diagnostic_updater dynamic_reconfigure)
find_package(Eigen3 REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)  # libsuitesparse-dev: supernodal sparse Cholesky
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_package(benchmark REQUIRED)
find_package(Torch REQUIRED)  # Debian's libtorch-dev (CPU); only hood_cloth_train links it
# The peers of issue 7 (only hood_cloth_peers links them): Bullet 3.24 (libbullet-dev, through
# its pkg-config file bullet.pc: float build, soft bodies) and MuJoCo 2.2.2 (libmujoco-dev, its
# CMake package mujoco::mujoco).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(mujoco REQUIRED)

add_message_files(FILES GarmentMesh.msg BodyMesh.msg TrainProgress.msg)
add_service_files(FILES AttachPins.srv DetachPins.srv Reset.srv SetMaterial.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/Cloth.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES hood_cloth_core hood_cloth_ros
  CATKIN_DEPENDS roscpp rosbag std_msgs geometry_msgs sensor_msgs visualization_msgs tf2 tf2_ros
                 tf2_msgs message_runtime nodelet diagnostic_updater dynamic_reconfigure)

# Warnings are errors on our own code only; third-party headers come in as SYSTEM includes.
set(HOOD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror)
if(HOOD_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC's flow analysis with the sanitizers' instrumentation reports false maybe-uninitialized
  # values inside libstdc++ (std::regex in body_sequence.cpp): a sanitizer build is not the
  # place for that warning (the normal build keeps it, as an error).
  list(APPEND HOOD_WARNINGS -Wno-maybe-uninitialized)
endif()

# One static library per concern, so each part builds and tests on its own. The sources of a
# concern are every .cpp under src/<concern>/.
function(hood_concern_library name)
  cmake_parse_arguments(ARG "" "" "DEPS;SYSTEM_INCLUDES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(sources)
    add_library(hood_cloth_${name} STATIC ${sources})
    target_include_directories(hood_cloth_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
    target_include_directories(hood_cloth_${name} SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR} ${ARG_SYSTEM_INCLUDES})
    target_compile_options(hood_cloth_${name} PRIVATE ${HOOD_WARNINGS})
    target_link_libraries(hood_cloth_${name} PUBLIC ${ARG_DEPS} fmt::fmt Threads::Threads)
  else()
    add_library(hood_cloth_${name} INTERFACE)
    target_include_directories(hood_cloth_${name} INTERFACE ${PROJECT_SOURCE_DIR}/include)
    target_include_directories(hood_cloth_${name} SYSTEM INTERFACE ${EIGEN3_INCLUDE_DIR} ${ARG_SYSTEM_INCLUDES})
    target_link_libraries(hood_cloth_${name} INTERFACE ${ARG_DEPS} fmt::fmt Threads::Threads)
  endif()
endfunction()

# ---- core: no roscpp, no libtorch ----
hood_concern_library(mesh DEPS assimp::assimp nlohmann_json::nlohmann_json)
hood_concern_library(spatial DEPS hood_cloth_mesh)
hood_concern_library(body DEPS hood_cloth_mesh hood_cloth_spatial urdfdom::urdfdom_model yaml-cpp)
hood_concern_library(assets DEPS hood_cloth_body hood_cloth_mesh)
hood_concern_library(mocap DEPS hood_cloth_body hood_cloth_assets)
hood_concern_library(physics DEPS hood_cloth_mesh hood_cloth_spatial ${CHOLMOD_LIBRARY} ${CMAKE_DL_LIBS}
  SYSTEM_INCLUDES ${CHOLMOD_INCLUDE_DIR})
hood_concern_library(graph DEPS hood_cloth_mesh hood_cloth_spatial)
hood_concern_library(model DEPS hood_cloth_graph hood_cloth_physics nlohmann_json::nlohmann_json)
hood_concern_library(viz DEPS PNG::PNG)
hood_concern_library(sim DEPS hood_cloth_body hood_cloth_physics hood_cloth_graph hood_cloth_model
                              yaml-cpp nlohmann_json::nlohmann_json)
add_library(hood_cloth_core INTERFACE)
target_link_libraries(hood_cloth_core INTERFACE hood_cloth_mesh hood_cloth_spatial hood_cloth_body
  hood_cloth_assets hood_cloth_mocap
  hood_cloth_physics hood_cloth_graph hood_cloth_model hood_cloth_sim hood_cloth_viz)

# ---- ROS layer ----
hood_concern_library(ros DEPS hood_cloth_core ${catkin_LIBRARIES}
  SYSTEM_INCLUDES ${catkin_INCLUDE_DIRS} ${CATKIN_DEVEL_PREFIX}/include)
if(TARGET hood_cloth_ros)
  get_target_property(ros_type hood_cloth_ros TYPE)
  if(NOT ros_type STREQUAL "INTERFACE_LIBRARY")
    add_dependencies(hood_cloth_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  endif()
endif()

# ---- training: the libtorch network, the physics loss, the trainer (links core + libtorch) ----
hood_concern_library(train DEPS hood_cloth_core ${TORCH_LIBRARIES})

# ---- peers: Bullet's and MuJoCo's cloth on the project's scenes, against Newton (issue 7) ----
hood_concern_library(peers DEPS hood_cloth_ros hood_cloth_core PkgConfig::BULLET mujoco::mujoco)

# ---- stress: the stability stress suite (issue 7): long rollouts under abuse, both solvers ----
hood_concern_library(stress DEPS hood_cloth_ros hood_cloth_core)

# ---- executables: a few lines each around the libraries ----
function(hood_executable name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${HOOD_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARGN} CLI11::CLI11)
endfunction()
file(GLOB tool_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
foreach(src ${tool_sources})
  get_filename_component(tool ${src} NAME_WE)
  if(tool MATCHES "^hood_(train|eval)")
    hood_executable(${tool} ${src} hood_cloth_train hood_cloth_ros hood_cloth_core)
  elseif(tool STREQUAL "hood_peers")
    hood_executable(${tool} ${src} hood_cloth_peers hood_cloth_ros hood_cloth_core)
  elseif(tool STREQUAL "hood_stress")
    hood_executable(${tool} ${src} hood_cloth_stress hood_cloth_ros hood_cloth_core)
  else()
    hood_executable(${tool} ${src} hood_cloth_ros hood_cloth_core)
  endif()
endforeach()

# ---- trainer_node: the trainer from ROS parameters, progress on a topic (ROS + libtorch) ----
add_library(hood_cloth_ros_train STATIC src/ros/train/trainer_node.cpp)
target_compile_options(hood_cloth_ros_train PRIVATE ${HOOD_WARNINGS})
target_link_libraries(hood_cloth_ros_train PUBLIC hood_cloth_ros hood_cloth_train)
add_dependencies(hood_cloth_ros_train ${PROJECT_NAME}_generate_messages_cpp)
hood_executable(trainer_node src/nodes/trainer_node.cpp hood_cloth_ros_train)

# ---- the live node: cloth_node, and the same class as a nodelet (nodelet_plugins.xml) ----
hood_executable(cloth_node src/nodes/cloth_node.cpp hood_cloth_ros hood_cloth_core)
add_library(hood_cloth_nodelet SHARED src/nodes/cloth_nodelet.cpp)
target_compile_options(hood_cloth_nodelet PRIVATE ${HOOD_WARNINGS})
target_link_libraries(hood_cloth_nodelet PRIVATE hood_cloth_ros hood_cloth_core)
# Debian's nodelet finds plugins through ROS 2 pluginlib's ament index: register the package and
# its plugin description in the devel space; an environment hook puts that on AMENT_PREFIX_PATH.
set(HOOD_AMENT_INDEX ${CATKIN_DEVEL_PREFIX}/share/ament_index/resource_index)
file(WRITE ${HOOD_AMENT_INDEX}/packages/${PROJECT_NAME} "")
file(WRITE ${HOOD_AMENT_INDEX}/nodelet__pluginlib__plugin/${PROJECT_NAME}
     "share/${PROJECT_NAME}/nodelet_plugins.xml")
foreach(file nodelet_plugins.xml package.xml)  # pluginlib reads the package name beside the xml
  configure_file(${file} ${CATKIN_DEVEL_PREFIX}/share/${PROJECT_NAME}/${file} COPYONLY)
endforeach()
catkin_add_env_hooks(50.hood_cloth_ament SHELLS sh DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/env-hooks)

# ---- benchmarks: bench/*.cpp, built by `make benchmarks`, never part of the test run ----
file(GLOB bench_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
add_custom_target(benchmarks)
foreach(src ${bench_sources})
  get_filename_component(bench ${src} NAME_WE)
  add_executable(${bench} EXCLUDE_FROM_ALL ${src})
  target_compile_options(${bench} PRIVATE ${HOOD_WARNINGS})
  target_link_libraries(${bench} PRIVATE hood_cloth_core benchmark::benchmark CLI11::CLI11)
  target_compile_definitions(${bench} PRIVATE HOOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(bench STREQUAL "bench_engine")  # compares the engine with libtorch's NetworkPredictor
    target_link_libraries(${bench} PRIVATE hood_cloth_train)
  elseif(bench STREQUAL "bench_corrections")  # plays the scenes' motion bags (SceneMotion)
    target_link_libraries(${bench} PRIVATE hood_cloth_ros)
  endif()
  add_dependencies(benchmarks ${bench})
endforeach()

# ---- tests: one gtest binary per folder of test/, mirroring src/ ----
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB test_dirs LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/test/*)
  foreach(dir ${test_dirs})
    get_filename_component(concern ${dir} NAME)
    file(GLOB test_sources CONFIGURE_DEPENDS ${dir}/test_*.cpp)
    if(IS_DIRECTORY ${dir} AND test_sources AND NOT concern STREQUAL "rostest")
      catkin_add_gtest(test_${concern} ${test_sources} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      target_compile_options(test_${concern} PRIVATE ${HOOD_WARNINGS})
      target_link_libraries(test_${concern} GTest::gtest_main)
      target_compile_definitions(test_${concern} PRIVATE
        HOOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HOOD_BINARY_DIR="${CATKIN_DEVEL_PREFIX}")
      if(concern STREQUAL "ros")
        target_link_libraries(test_${concern} hood_cloth_ros hood_cloth_core)
      elseif(concern STREQUAL "tools")
        target_link_libraries(test_${concern} hood_cloth_ros hood_cloth_core)
        add_dependencies(test_${concern} hood_sim)  # the tests run the real executables
      elseif(concern STREQUAL "peers")
        target_link_libraries(test_${concern} hood_cloth_peers hood_cloth_core)
      elseif(concern STREQUAL "stress")
        target_link_libraries(test_${concern} hood_cloth_stress hood_cloth_core)
      elseif(concern STREQUAL "train")
        target_link_libraries(test_${concern} hood_cloth_train hood_cloth_core)
        add_dependencies(test_${concern} hood_train)  # test_distributed runs it
      else()
        target_link_libraries(test_${concern} hood_cloth_core)
      endif()
    endif()
  endforeach()

  # rostests: the real node and real ROS tools, each with a gtest client.
  add_rostest_gtest(test_fk_vs_rsp test/rostest/fk_vs_robot_state_publisher.test
                    test/rostest/test_fk_vs_rsp.cpp)
  target_compile_options(test_fk_vs_rsp PRIVATE ${HOOD_WARNINGS})
  target_link_libraries(test_fk_vs_rsp hood_cloth_ros hood_cloth_core)
  # cloth_node: one gtest client against the node and against the nodelet; hztest on its rate.
  add_rostest_gtest(test_cloth_node test/rostest/cloth_node.test test/rostest/test_cloth_node.cpp)
  target_compile_options(test_cloth_node PRIVATE ${HOOD_WARNINGS})
  target_compile_definitions(test_cloth_node PRIVATE HOOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(test_cloth_node hood_cloth_ros hood_cloth_core)
  add_dependencies(test_cloth_node cloth_node hood_cloth_nodelet)
  add_rostest(test/rostest/cloth_nodelet.test DEPENDENCIES test_cloth_node)
  add_rostest(test/rostest/cloth_node_hz.test DEPENDENCIES cloth_node)
  add_rostest_gtest(test_cloth_node_inputs test/rostest/cloth_node_inputs.test
                    test/rostest/test_cloth_node_inputs.cpp)
  target_compile_options(test_cloth_node_inputs PRIVATE ${HOOD_WARNINGS})
  target_compile_definitions(test_cloth_node_inputs PRIVATE HOOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(test_cloth_node_inputs hood_cloth_ros hood_cloth_core)
  add_dependencies(test_cloth_node_inputs cloth_node)
  add_rostest_gtest(test_cloth_node_network test/rostest/cloth_node_network.test
                    test/rostest/test_cloth_node_network.cpp)
  target_compile_options(test_cloth_node_network PRIVATE ${HOOD_WARNINGS})
  target_compile_definitions(test_cloth_node_network PRIVATE HOOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(test_cloth_node_network hood_cloth_ros hood_cloth_core)
  add_rostest_gtest(test_trainer_node test/rostest/trainer_node.test
                    test/rostest/test_trainer_node.cpp)
  target_compile_options(test_trainer_node PRIVATE ${HOOD_WARNINGS})
  target_link_libraries(test_trainer_node hood_cloth_ros hood_cloth_core)
  add_dependencies(test_trainer_node trainer_node)
endif()
