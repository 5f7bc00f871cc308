# End-to-end checks of the command-line tool (behaviour, exit codes and messages).
if(NOT TARGET softshape)
  return()
endif()
set(cli $<TARGET_FILE:softshape>)
add_test(NAME cli.model_json COMMAND ${cli} model --robot sv2 --q 0.3,-0.1,-0.002,0.2,0.1 --json)
set_tests_properties(cli.model_json PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "\"coordinates\": \\[[^]]*\"S2.dy\"")
add_test(NAME cli.model_rejects_bad_number COMMAND ${cli} model --robot sv2 --q 0.3,x,0,0,0)
set_tests_properties(cli.model_rejects_bad_number PROPERTIES LABELS integration WILL_FAIL TRUE)
add_test(NAME cli.model_bad_number_message COMMAND ${cli} model --robot sv2 --q 0.3,x,0,0,0)
set_tests_properties(cli.model_bad_number_message PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "option --q: item 'x' of '0.3,x,0,0,0' is not a finite number")
add_test(NAME cli.model_wrong_count COMMAND ${cli} model --robot sv1 --q 0.3,0)
set_tests_properties(cli.model_wrong_count PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "got 2 values in '0.3,0', expected 3")
add_test(NAME cli.model_unknown_robot COMMAND ${cli} model --robot does-not-exist)
set_tests_properties(cli.model_unknown_robot PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "not a built-in robot")
add_test(NAME cli.simulate_sv1_reaches_target
  COMMAND ${cli} simulate --robot sv1 --controller psatid-poly --gains kp=15,kd=1,ki=11,p=2
          --target 0.2,0,0 --duration 4)
set_tests_properties(cli.simulate_sv1_reaches_target PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "S1.dx +0.2 +0.19[89][0-9]*")
add_test(NAME cli.simulate_accepts_rtol
  COMMAND ${cli} simulate --robot sv1 --controller psatid-poly --gains kp=15,kd=1,ki=11,p=2
          --target 0.2,0,0 --duration 4 --rtol 3e-5)
set_tests_properties(cli.simulate_accepts_rtol PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "rosenbrock \\(rtol 3e-05\\).*S1.dx +0.2 +0.19[89][0-9]*")
add_test(NAME cli.simulate_rejects_bad_rtol
  COMMAND ${cli} simulate --robot sv1 --controller pd --gains kp=1,kd=0.1 --target 0,0,0 --rtol 2)
set_tests_properties(cli.simulate_rejects_bad_rtol PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "option --rtol: value 2: expected a relative tolerance in 1e-12..0.1")
add_test(NAME cli.simulate_rejects_unknown_controller
  COMMAND ${cli} simulate --robot sv1 --controller pdx --gains kp=1,kd=0 --target 0,0,0)
set_tests_properties(cli.simulate_rejects_unknown_controller PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "controller 'pdx' is unknown")
add_test(NAME cli.simulate_rejects_infeasible_passive_target
  COMMAND ${cli} simulate --robot sv2 --controller pidplus --gains kp=10,kd=1,ki=5 --passive-target 3,0)
set_tests_properties(cli.simulate_rejects_infeasible_passive_target PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "infeasible")

# One vocabulary (README "The command-line tool"): bad usage exits 2 with one line naming the flag,
# the value and the expectation. expect_exit.sh checks the exit code exactly and the output.
set(expect sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh)
function(softshape_cli_test name code regex)
  add_test(NAME cli.${name} COMMAND ${expect} ${code} ${regex} ${cli} ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES LABELS integration)
endfunction()
softshape_cli_test(usage_mistyped_subcommand 2
  "^softshape: unknown subcommand 'simulat': did you mean 'simulate'\\?$" simulat --robot sv1)
softshape_cli_test(usage_unknown_subcommand_lists_commands 2
  "^softshape: unknown subcommand 'frobnicate': expected one of model, simulate, experiment" frobnicate)
softshape_cli_test(usage_no_subcommand 2 "^softshape: a subcommand is required")
softshape_cli_test(usage_unknown_option 2
  "^softshape simulate: unknown option '--durration': did you mean '--duration'\\?$"
  simulate --robot sv1 --durration 3 --target 0,0,0)
softshape_cli_test(usage_unknown_option_with_value 2
  "^softshape experiment: unknown option '--job': did you mean '--jobs'\\?$" experiment SI --job=2)
softshape_cli_test(usage_jobs_zero 2
  "^softshape experiment: option --jobs: value '0': expected an integer ≥ 1$" experiment SI --jobs 0)
softshape_cli_test(usage_jobs_negative 2
  "^softshape experiment: option --jobs: value '-3': expected an integer ≥ 1$" experiment SI -j -3)
softshape_cli_test(usage_non_numeric_duration 2
  "^softshape tune: option --duration: value 'abc': expected a finite number > 0 s$"
  tune --duration abc)
softshape_cli_test(usage_non_numeric_seed 2
  "^softshape simulate: option --seed: value 'x1': expected a non-negative integer$"
  simulate --target 0,0,0 --seed x1)
softshape_cli_test(usage_rate_out_of_range 2
  "^softshape run: option --rate: value '0': expected a number in 1..1000 Hz$"
  run --virtual --target 0,0,0 --rate 0)
softshape_cli_test(usage_bad_path 2
  "^softshape experiment: option --path: value 'direct': expected torque or stack$"
  experiment SI --path direct)
softshape_cli_test(usage_bad_tune_path 2
  "^softshape tune: option --path: value 'direct': expected torque or stack$"
  tune --robot sv1 --path direct)
softshape_cli_test(usage_flag_without_effect 2
  "^softshape experiment: option --python: has no effect with --no-plots$"
  experiment SI --no-plots --python /usr/bin/python3)
softshape_cli_test(help_exits_0 0 "--duration" simulate --help)
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  set(hash_regex "[0-9a-f]{12}")
else()
  set(hash_regex "unknown")
endif()
softshape_cli_test(version 0
  "^softshape ${PROJECT_VERSION} \\(git ${hash_regex}\\)$" --version)
softshape_cli_test(experiment_spec_robot_override 0
  "^--robot sv2 overrides the spec's robot sv1$"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --robot sv2 --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_spec_overrides)
softshape_cli_test(experiment_spec_path_override 0
  "^--path stack overrides the spec's control path torque$"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --path stack --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_spec_overrides)
softshape_cli_test(experiment_print_spec_with_file 2
  "^softshape experiment: option --print-spec: prints built-in specs only"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --print-spec)
