# Layer 6: inverse dynamics along a motion (platform, cranks, rods, compensation), trajectories.
# Before it: compensation. After it: workspace, optimisation, report, cli.
add_library(cp_dynamics dynamics.cpp trajectory.cpp)
add_library(counterpoise::dynamics ALIAS cp_dynamics)
target_include_directories(cp_dynamics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cp_dynamics PUBLIC cp_compensation PRIVATE fmt::fmt)
