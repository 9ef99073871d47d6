# Oracle tests: our code against independent peers (label `oracle`): a dense solve of the MINCO
# system, a KKT solve of the minimum-jerk QP, liblbfgs (Debian) for L-BFGS.
find_path(LBFGS_INCLUDE_DIR lbfgs.h REQUIRED)
find_library(LBFGS_LIBRARY lbfgs REQUIRED)
add_library(lbfgs_peer INTERFACE)
target_include_directories(lbfgs_peer INTERFACE ${LBFGS_INCLUDE_DIR})
target_link_libraries(lbfgs_peer INTERFACE ${LBFGS_LIBRARY})
gpa_add_tests(oracle gpa_server lbfgs_peer)
