# A project of a user's own that finds an installed clutterpick and links its world.
cmake_minimum_required(VERSION 3.25)
project(clutterpick_outside LANGUAGES C CXX)
find_package(clutterpick 0.1 REQUIRED)
add_executable(slide_once slide_once.cc)
target_link_libraries(slide_once PRIVATE clutterpick::world)
