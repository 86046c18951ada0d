# A third-party plugin project: built against the installed sense SDK only
# (find_package(sense)), with no access to sense's source tree.
cmake_minimum_required(VERSION 3.25)
project(sense_thirdparty_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(sense 0.1 REQUIRED)
sense_add_plugin(plant drift drift.cpp)
sense_add_plugin(rule passthrough passthrough.cpp)
sense_add_plugin(rule hold_on_loss hold_on_loss.cpp)
sense_add_plugin(spec reach_and_stay reach_and_stay.cpp)
