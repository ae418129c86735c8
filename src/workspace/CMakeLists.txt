# Layer 6: the reachable workspace (OMPL sampling, CGAL bounds). Before it comes compensation.
find_package(ompl REQUIRED)
find_package(CGAL REQUIRED)
add_library(cp_workspace sampling.cpp hull.cpp home_height.cpp)
add_library(counterpoise::workspace ALIAS cp_workspace)
target_include_directories(cp_workspace PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(cp_workspace SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(cp_workspace PUBLIC cp_statics PRIVATE ${OMPL_LIBRARIES} CGAL::CGAL)
