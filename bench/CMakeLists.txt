# One benchmark executable per layer, from bench/<layer>/*.cpp.
urteleop_benchmark(math       DEPS urteleop::math)
urteleop_benchmark(kinematics DEPS urteleop::kinematics)
urteleop_benchmark(ur         DEPS urteleop::ur)
# The shared fixtures sit beside the repository. An absolute path, because __FILE__ is relative
# when ccache rewrites paths (base_dir).
if(TARGET bench_ur)
  get_filename_component(urteleop_shared_fixtures "${PROJECT_SOURCE_DIR}/../shared/fixtures" ABSOLUTE)
  target_compile_definitions(bench_ur PRIVATE URTELEOP_SHARED_FIXTURES="${urteleop_shared_fixtures}")
endif()
urteleop_benchmark(sim        DEPS urteleop::sim)
urteleop_benchmark(teleop     DEPS urteleop::teleop urteleop::sim)
