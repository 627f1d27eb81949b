# A downstream project built against an installed pathfollow
# (tests/downstream/check_install.sh): `deploy` links only the policy
# runtime, `drive` the whole library.
cmake_minimum_required(VERSION 3.20)
project(pathfollow_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pathfollow 0.1 REQUIRED)

add_executable(deploy deploy.cc)
target_link_libraries(deploy PRIVATE pathfollow::policy)

add_executable(drive drive.cc)
target_link_libraries(drive PRIVATE pathfollow::core)
