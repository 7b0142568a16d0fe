# Named objectives and constraints over an evaluation, one file each (self-registering).
# Each file registers itself in a static initialiser that nothing else references, so the archive is
# linked whole (otherwise the linker would drop those files): fgs_objectives is an interface target that
# links the real library fgs_objectives_impl with the WHOLE_ARCHIVE feature.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fgs_objectives_impl STATIC ${sources})
target_include_directories(fgs_objectives_impl PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(fgs_objectives_impl PUBLIC fgs_options fgs_evaluate)
add_library(fgs_objectives INTERFACE)
target_link_libraries(fgs_objectives INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,fgs_objectives_impl>")
add_library(fgs::objectives ALIAS fgs_objectives)
