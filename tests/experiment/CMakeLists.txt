file(GLOB experiment_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(experiment_test SOURCES ${experiment_test_sources} LIBS softshape::experiment LABELS unit)

# Campaigns at scale through the CLI (docs/scaling.md): shards and merge, --case, --resume after
# SIGKILL and SIGINT, the MPI runner against the threaded one, a bad factor path.
if(TARGET softshape)
  set(cli $<TARGET_FILE:softshape>)
  set(campaign_spec ${CMAKE_CURRENT_SOURCE_DIR}/cli/small_campaign.yaml)
  foreach(script campaign_shards campaign_resume campaign_mpi campaign_plots)
    add_test(NAME cli.${script}
      COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/${script}.sh ${cli} ${campaign_spec}
              ${CMAKE_CURRENT_BINARY_DIR}/${script}.d)
    set_tests_properties(cli.${script} PROPERTIES LABELS integration SKIP_RETURN_CODE 77
      TIMEOUT 300)
  endforeach()
  add_test(NAME cli.campaign_slurm_array
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/slurm_array.sh ${cli} ${campaign_spec}
            ${CMAKE_CURRENT_BINARY_DIR}/campaign_slurm_array.d
            ${PROJECT_SOURCE_DIR}/tools/slurm/campaign.sbatch)
  set_tests_properties(cli.campaign_slurm_array PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME cli.campaign_bad_path
    COMMAND sh ${PROJECT_SOURCE_DIR}/tests/apps/expect_exit.sh 2
      "field 'campaign.grid\\[0\\].path': value 'plant.segments\\[0\\].young': no such numeric field of robot sv1: expected one of plant.gravity\\[0\\]"
      ${cli} experiment ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_path.yaml --no-plots
      --out ${CMAKE_CURRENT_BINARY_DIR}/bad_path.d)
  set_tests_properties(cli.campaign_bad_path PROPERTIES LABELS integration)
endif()
