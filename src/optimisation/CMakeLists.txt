# Layer 7: the optimiser. Variables (layout), rows, the exchange solvers (Ipopt; Clp for the convex
# forms), the peak search and the orchestration. Ipopt and Clp are linked PRIVATE: their headers
# never leak past this layer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
add_library(cp_optimisation layout.cpp rows.cpp exchange.cpp convex.cpp peak_search.cpp limits.cpp optimise.cpp ipopt_adapter.cpp kkt_solver.cpp)
add_library(counterpoise::optimisation ALIAS cp_optimisation)
target_include_directories(cp_optimisation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cp_optimisation PUBLIC cp_workspace cp_compensation PRIVATE PkgConfig::IPOPT PkgConfig::CLP)
# gcc's whole-unit inlining budget (inline-unit-growth, 40 % of the unit) runs out in these two
# units of automatic-differentiation code and leaves Eigen's fixed-size kernels as calls: the peak
# search's evaluation ran 1.4 to 2 times slower for it (bench_optimise, docs/performance.md).
# -fno-math-errno lets the pool loops' square roots vectorise (sqrt is correctly rounded either way,
# so no number changes; nothing here reads errno).
set_source_files_properties(peak_search.cpp rows.cpp PROPERTIES COMPILE_OPTIONS
  "$<$<CXX_COMPILER_ID:GNU>:--param=inline-unit-growth=400;--param=large-function-growth=400>;-fno-math-errno")
