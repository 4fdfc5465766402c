cmake_minimum_required(VERSION 3.20)
project(edgegroups_minimal LANGUAGES CXX)
find_package(edgegroups REQUIRED)
add_executable(minimal main.cpp)
target_compile_features(minimal PRIVATE cxx_std_17)
# The public header must compile clean with every warning as an error.
target_compile_options(minimal PRIVATE -Wall -Wextra -Werror)
target_link_libraries(minimal PRIVATE edgegroups::edgegroups)
