# softshape_fuzz: mutation fuzzing of every input kind (tests/fuzz/fuzz_inputs.cpp, docs/reliability.md).
# CTest runs a short seeded pass of each kind; `softshape_fuzz --count N` runs any number.
foreach(needed softshape_experiment softshape_rig softshape_hw softshape_control softshape_dynamics)
  if(NOT TARGET ${needed})
    return()
  endif()
endforeach()
add_executable(softshape_fuzz fuzz_inputs.cpp)
target_link_libraries(softshape_fuzz PRIVATE softshape::experiment softshape::rig softshape::hw
  softshape::control softshape::dynamics softshape::runlog softshape::model)
softshape_target_warnings(softshape_fuzz)
foreach(kind robot spec rig log gains dxl bno055)
  add_test(NAME fuzz.${kind} COMMAND softshape_fuzz --kind ${kind} --count 2000 --seed 1)
  set_tests_properties(fuzz.${kind} PROPERTIES LABELS integration
    ENVIRONMENT "SOFTSHAPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
