# Layer 1: design and state files -> plain SI structs. The only layer that sees nlohmann::json.
add_library(cp_design parse_design.cpp parse_state.cpp json_reader.cpp atomic_file.cpp interrupt.cpp)
add_library(counterpoise::design ALIAS cp_design)
target_include_directories(cp_design PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cp_design PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
