# libFuzzer targets for every reader (PROHEART_FUZZ=ON, clang only; scripts/fuzz.sh builds and
# runs them). The libraries are compiled with -fsanitize=fuzzer-no-link plus ASan and UBSan (the
# top CMakeLists turns PROHEART_SANITIZE on), the targets linked with -fsanitize=fuzzer.
# Seed corpora: fuzz/corpus/<target>/ (small valid files of each format, committed).
function(proheart_fuzz_target name source lib)
  add_executable(fuzz_${name} ${source})
  target_link_libraries(fuzz_${name} PRIVATE ${lib})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE ${ARGN})
  list(APPEND PROHEART_FUZZ_TARGETS fuzz_${name})
  set(PROHEART_FUZZ_TARGETS ${PROHEART_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

proheart_fuzz_target(nifti fuzz_images.cpp proheart_image PROHEART_FUZZ_EXT=".nii")
proheart_fuzz_target(metaimage fuzz_images.cpp proheart_image PROHEART_FUZZ_EXT=".mha")
proheart_fuzz_target(image_h5 fuzz_images.cpp proheart_image PROHEART_FUZZ_EXT=".h5")
proheart_fuzz_target(dicom fuzz_dicom.cpp proheart_image)
proheart_fuzz_target(contours fuzz_contours.cpp proheart_image)
proheart_fuzz_target(obj fuzz_surfaces.cpp proheart_surface PROHEART_FUZZ_EXT=".obj")
proheart_fuzz_target(ply fuzz_surfaces.cpp proheart_surface PROHEART_FUZZ_EXT=".ply")
proheart_fuzz_target(stl fuzz_surfaces.cpp proheart_surface PROHEART_FUZZ_EXT=".stl")
proheart_fuzz_target(vtp fuzz_surfaces.cpp proheart_surface PROHEART_FUZZ_EXT=".vtp")
proheart_fuzz_target(vtu fuzz_tet_meshes.cpp proheart_tetmesh PROHEART_FUZZ_EXT=".vtu")
proheart_fuzz_target(medit fuzz_tet_meshes.cpp proheart_tetmesh PROHEART_FUZZ_EXT=".mesh")
proheart_fuzz_target(heart_model fuzz_hdf5.cpp proheart_io PROHEART_FUZZ_KIND=0)
proheart_fuzz_target(time_series fuzz_hdf5.cpp proheart_io PROHEART_FUZZ_KIND=1)
proheart_fuzz_target(scene fuzz_scene.cpp proheart_mechanics)
add_custom_target(fuzz_all DEPENDS ${PROHEART_FUZZ_TARGETS})

# The seed corpus generator (no fuzzer main): scripts/fuzz.sh --corpus.
add_executable(fuzz_make_corpus make_corpus.cpp)
target_link_libraries(fuzz_make_corpus PRIVATE proheart_io)
