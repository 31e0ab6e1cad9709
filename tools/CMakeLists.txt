add_executable(impulse main.cpp)
target_link_libraries(impulse PRIVATE impulse_engine)
