# brushlab_add_library(NAME name SRCS ... [PUBLIC_LINK_LIBS ...] [PRIVATE_LINK_LIBS ...])
# One library per module folder. Without SRCS it is an INTERFACE library
# that only fixes the module's place in the dependency graph.
function(brushlab_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK_LIBS;PRIVATE_LINK_LIBS" ${ARGN})
  set(target brushlab_${ARG_NAME})
  if(ARG_SRCS)
    add_library(${target} STATIC ${ARG_SRCS})
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LINK_LIBS} PRIVATE ${ARG_PRIVATE_LINK_LIBS})
  else()
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC_LINK_LIBS})
  endif()
endfunction()

# brushlab_add_test(NAME module/test_name SRCS ... [LINK_LIBS ...])
# Registers every GoogleTest case as `module/test_name.Suite.Case`, so that
# `ctest -R calibration/` runs one module.
function(brushlab_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;LINK_LIBS" ${ARGN})
  string(REPLACE "/" "_" target ${ARG_NAME})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_LINK_LIBS} brushlab_test_main)
  gtest_discover_tests(${target}
    TEST_PREFIX "${ARG_NAME}."
    DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "BRUSHLAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};BRUSHLAB_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()
