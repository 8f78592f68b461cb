# tests/fuzz: libFuzzer targets (docs/hardening.md, "Meshes and fuzzing"). Built only
# with -DPTPB_FUZZ=ON and clang (`make fuzz` -> build-fuzz/); the whole library is then
# compiled with -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt).
#   fuzz_scene       the scene loader: JSON text, a NUL, then one --set override a line
#   fuzz_mesh        mesh loading (OBJ, PLY through assimp): first byte picks the format
#   fuzz_render_dir  the tools' reader of a render directory: meta.json, a NUL, then
#                    transient.npy (render_dir_load, and ptpb_npy_read_f32 as converge uses)
# Run them with tools/fuzz.sh [SECONDS] (seed corpora: tests/fuzz/corpus/NAME/).
foreach(name fuzz_scene fuzz_mesh fuzz_render_dir)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.c ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_util.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/apps)
  target_link_libraries(${name} PRIVATE ptpb_lib PkgConfig::CJSON m)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
target_sources(fuzz_render_dir PRIVATE ${CMAKE_SOURCE_DIR}/apps/render_dir.c ${CMAKE_SOURCE_DIR}/apps/tool.c)
