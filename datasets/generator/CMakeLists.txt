# pong_dataset_generator: objects x captures from a manifest. It sits above pong_datasets and
# pong_capture (added after capture/ in the top-level CMakeLists.txt).
add_library(pong_dataset_generator dataset.cpp)
target_include_directories(pong_dataset_generator PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_dataset_generator PUBLIC pong_datasets pong_capture PRIVATE pong_warnings)

add_library(pong_dataset_commands commands.cpp)
target_link_libraries(pong_dataset_commands PUBLIC pong_dataset_generator CLI11::CLI11 PRIVATE pong_warnings)
