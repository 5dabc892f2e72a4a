# Dependencies run one way: core <- photometry <- ... <- app.
reflector_add_module(core
  SOURCES core/error.cpp core/text_scanner.cpp core/text_encoding.cpp core/file_io.cpp core/csv.cpp)

find_package(Eigen3 REQUIRED NO_MODULE)
reflector_add_module(photometry
  SOURCES photometry/cgamma_matrix.cpp photometry/symmetry.cpp photometry/photometric_file.cpp
          photometry/cgamma_format.cpp photometry/ies.cpp photometry/eulumdat.cpp photometry/photometric_io.cpp
          photometry/smoothing.cpp
  DEPENDS reflector_core
  PRIVATE_DEPENDS Eigen3::Eigen)

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
reflector_add_module(trace
  SOURCES trace/scene.cpp trace/lamp.cpp trace/material.cpp trace/light_tracer.cpp trace/far_field.cpp
          trace/fast_method.cpp trace/height_field_horizon.cpp trace/raw_throughput.cpp
  DEPENDS reflector_photometry
  PRIVATE_DEPENDS embree TBB::tbb)

find_package(OpenMesh REQUIRED)
reflector_add_module(geometry
  SOURCES geometry/border.cpp geometry/lattice.cpp geometry/tessellation.cpp geometry/triangle_mesh.cpp
          geometry/reflector_surface.cpp geometry/mesh_io.cpp geometry/heights_csv.cpp geometry/profile_csv.cpp geometry/shapes.cpp
          geometry/symmetry_map.cpp geometry/constraint_penalty.cpp geometry/delaunay.cpp geometry/akima.cpp
          geometry/resolution.cpp geometry/wrapper.cpp geometry/slope_limit.cpp
  DEPENDS reflector_core
  PRIVATE_DEPENDS OpenMeshCore)

reflector_add_module(problem
  SOURCES problem/problem.cpp
  DEPENDS reflector_geometry reflector_photometry nlohmann_json::nlohmann_json)

reflector_add_module(simulation
  SOURCES simulation/optical_set.cpp
  DEPENDS reflector_problem reflector_trace)

find_package(NLopt REQUIRED)
reflector_add_module(optimize
  SOURCES optimize/objective.cpp optimize/status.cpp optimize/brute_force.cpp optimize/alternatives.cpp
          optimize/conic_start.cpp optimize/mapped_start.cpp optimize/least_squares.cpp optimize/design.cpp
  DEPENDS reflector_simulation nlohmann_json::nlohmann_json
  PRIVATE_DEPENDS NLopt::nlopt Eigen3::Eigen TBB::tbb)

reflector_add_module(app
  SOURCES app/command_simulate.cpp app/cli.cpp app/command_info.cpp app/command_mesh.cpp app/mesh_summary.cpp app/profile_summary.cpp app/command_convert.cpp app/photometric_summary.cpp
          app/command_bench.cpp app/command_design.cpp app/design_run.cpp app/command_experiment.cpp app/unseen_targets.cpp app/form_error.cpp
  DEPENDS reflector_optimize reflector_simulation reflector_problem reflector_photometry reflector_trace nlohmann_json::nlohmann_json)

# `experiment` finds the paper's problems in the source tree unless --problems says otherwise.
target_compile_definitions(reflector_app PRIVATE REFLECTOR_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/assets/problems"
                                                 REFLECTOR_VERSION="${PROJECT_VERSION}")

# `demo` runs paper-A (its coarse variant: the target on the 4 x 8 lattice the paper's runs
# converged at) embedded in the binary (the Quick start's main job).
set(DEMO_PROBLEM_FILE "${PROJECT_SOURCE_DIR}/assets/problems/coarse/paper-A.json")
file(READ "${DEMO_PROBLEM_FILE}" DEMO_PROBLEM_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${DEMO_PROBLEM_FILE}")
configure_file(app/embedded_problem.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/app/embedded_problem.h" @ONLY)
target_include_directories(reflector_app PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")

add_executable(reflector app/main.cpp)
target_link_libraries(reflector PRIVATE reflector_app reflector_warnings)
