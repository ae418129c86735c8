# Layer 7: the optimiser. Variables (layout), rows, the exchange solvers (Ipopt; Clp for the convex
# forms), the peak search and the orchestration. Ipopt and Clp are linked PRIVATE: their headers
# never leak past this layer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
add_library(cp_optimisation layout.cpp rows.cpp exchange.cpp convex.cpp peak_search.cpp limits.cpp optimise.cpp ipopt_adapter.cpp)
add_library(counterpoise::optimisation ALIAS cp_optimisation)
target_include_directories(cp_optimisation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cp_optimisation PUBLIC cp_workspace cp_compensation PRIVATE PkgConfig::IPOPT PkgConfig::CLP)
