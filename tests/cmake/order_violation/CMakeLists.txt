# Episodes that reach the reports written after them: the module-order check must refuse it.
cmake_minimum_required(VERSION 3.25)
project(order_violation LANGUAGES NONE)
include(${BOUNDARIES})
add_library(scenario INTERFACE)
add_library(report INTERFACE)
add_library(eval INTERFACE)
target_link_libraries(eval INTERFACE scenario report)
clutterpick_module_order(scenario eval report)
