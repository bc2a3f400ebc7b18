# The native closed loop (toolkit/native/loop.cpp), built by scikit-build-core
# against the headers and libpinocchio_default of the pin wheel's cmeel.prefix.
#
# Optional: without a C++ compiler, or without Pinocchio's CMake package in the
# build environment, the package installs without it and every run uses the
# Python loop (toolkit.native says so in one line).
cmake_minimum_required(VERSION 3.18...3.30)
project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES NONE)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(WARNING "smc-toolkit: no C++ compiler found; installing without the "
                  "native loop (every run uses the Python loop)")
  return()
endif()
enable_language(CXX)

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)

# The cmeel prefixes of the build environment (pin, cmeel-eigen,
# cmeel-urdfdom-headers, cmeel-boost, coal...), and the pin version built
# against (the extension is refused under another one).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE SMC_CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE SMC_CMEEL_RESULT)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.version('pin'))"
  OUTPUT_VARIABLE SMC_PIN_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE SMC_PIN_RESULT)
if(NOT SMC_CMEEL_RESULT EQUAL 0 OR NOT SMC_PIN_RESULT EQUAL 0)
  message(WARNING "smc-toolkit: pin/cmeel not importable at build time; "
                  "installing without the native loop")
  return()
endif()
string(REPLACE ":" ";" SMC_CMEEL_PREFIXES "${SMC_CMEEL_PREFIXES}")
list(PREPEND CMAKE_PREFIX_PATH ${SMC_CMEEL_PREFIXES})

find_package(pinocchio CONFIG QUIET)
if(NOT pinocchio_FOUND)
  message(WARNING "smc-toolkit: Pinocchio's CMake package was not found in "
                  "${SMC_CMEEL_PREFIXES}; installing without the native loop")
  return()
endif()

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

nanobind_add_module(_native NB_STATIC toolkit/native/loop.cpp toolkit/native/reference.cpp)
target_compile_features(_native PRIVATE cxx_std_17)
# Never -march=native: the wheel's library is built for the baseline x86-64,
# and Eigen's alignment must match it. No FMA contraction either: the loop
# repeats the Python laws' floating-point operations one by one.
target_compile_options(_native PRIVATE -O2 -ffp-contract=off)
target_compile_definitions(_native PRIVATE SMC_PIN_VERSION="${SMC_PIN_VERSION}")
target_link_libraries(_native PRIVATE pinocchio::pinocchio_default)
# At run time libpinocchio_default is the one of the pin wheel next to us:
# site-packages/toolkit/native/_native*.so -> site-packages/cmeel.prefix/lib.
set_target_properties(_native PROPERTIES
  INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS _native LIBRARY DESTINATION toolkit/native)
