# A project of someone else's: it knows psfm only through find_package.
cmake_minimum_required(VERSION 3.16)
project(psfm_consumer LANGUAGES CXX)
find_package(psfm 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE psfm::psfm)
