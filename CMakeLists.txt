cmake_minimum_required(VERSION 3.20)
project(smactl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SMACTL_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(SMACTL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SMACTL_BENCH "Build the Google Benchmark programs in bench/" ON)

add_compile_options(-Wall -Wextra)
# A full test run builds twice (RelWithDebInfo and ASan), 3.2 GB with plain -g, and a CI machine's
# disk can be nearly full (CI once failed with "No space left on device" writing /tmp/cc*.s).
# -pipe keeps the assembler's input off /tmp; -gz compresses the debug sections, which
# debuggers and the sanitizers' symbolizers read as they are.
option(SMACTL_COMPRESS_DEBUG "Compress debug sections (-gz) to keep the build small" ON)
add_compile_options(-pipe)
if(SMACTL_COMPRESS_DEBUG)
  include(CheckCXXSourceCompiles)
  include(CMakePushCheckState)
  cmake_push_check_state(RESET)
  set(CMAKE_REQUIRED_FLAGS "-g -gz")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-gz")
  check_cxx_source_compiles("int main() { return 0; }" SMACTL_HAVE_GZ)
  cmake_pop_check_state()
  if(SMACTL_HAVE_GZ)
    add_compile_options(-gz)
    add_link_options(-gz)
  endif()
endif()
if(SMACTL_WERROR)
  add_compile_options(-Werror)
endif()
if(SMACTL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  # Eigen stops trusting glibc's 16-byte aligned malloc under ASan (__SANITIZE_ADDRESS__) and
  # switches to its own aligned allocator, while the prebuilt libceres frees with plain free():
  # Eigen objects crossing into Ceres (covariance, dense SVD) then fail with "free on address
  # which was not malloc()-ed". Keep the allocation scheme libceres was built with.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Libraries from Debian 12 packages (scripts/install-deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(COMEDI REQUIRED IMPORTED_TARGET comedilib)

add_subdirectory(common)
add_subdirectory(models)
add_subdirectory(trajectories)
add_subdirectory(identify)
add_subdirectory(optimizer)
add_subdirectory(runtime)
add_subdirectory(bin)

enable_testing()
find_package(GTest REQUIRED)
add_subdirectory(tests)
if(SMACTL_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
