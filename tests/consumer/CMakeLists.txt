# An out-of-tree host of the installed package (tests/consumer/run.sh builds it
# with -DCMAKE_PREFIX_PATH=<install prefix>; nothing here knows the source tree).
cmake_minimum_required(VERSION 3.22)
project(excellgen_consumer C CXX)
find_package(excellgen 0.1 CONFIG REQUIRED)

add_executable(consumer_c consumer.c)
set_target_properties(consumer_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(consumer_c PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(consumer_c PRIVATE excellgen::runtime)

add_executable(consumer_cpp consumer.cpp)
target_compile_options(consumer_cpp PRIVATE -Wall -Wextra -Werror)
if(TARGET excellgen::headless)
  find_package(Vulkan REQUIRED)
  target_compile_definitions(consumer_cpp PRIVATE CONSUMER_WITH_VULKAN)
  target_link_libraries(consumer_cpp PRIVATE excellgen::headless Vulkan::Vulkan)
else()
  target_link_libraries(consumer_cpp PRIVATE excellgen::runtime)
endif()

if(TARGET excellgen::runtime_shared)
  add_executable(consumer_c_shared consumer.c)
  target_compile_options(consumer_c_shared PRIVATE -Wall -Wextra -pedantic -Werror)
  target_link_libraries(consumer_c_shared PRIVATE excellgen::runtime_shared)
endif()
