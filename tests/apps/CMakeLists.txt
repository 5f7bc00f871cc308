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
add_test(NAME cli.simulate_sv1_reaches_target_torque
  COMMAND ${cli} simulate --robot sv1 --controller psatid-poly --gains kp=15,kd=1,ki=11,p=2
          --target 0.2,0,0 --duration 4 --path torque)
set_tests_properties(cli.simulate_sv1_reaches_target_torque PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "path torque.*S1.dx +0.2 +0.19[89][0-9]*")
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
softshape_cli_test(usage_devices_need_a_rig_file 2
  "^softshape experiment: option --backend devices: give the rig file with --rig rig.yaml$"
  experiment SI --backend devices)
softshape_cli_test(usage_rig_file_without_devices 2
  "^softshape experiment: option --rig: only used with --backend devices$"
  experiment SI --backend virtual --rig rig.yaml)
softshape_cli_test(usage_virtual_backend_refuses_the_torque_path 2
  "^softshape experiment: option --path torque: the virtual backend drives motor currents"
  experiment SI --backend virtual --path torque)
softshape_cli_test(usage_bad_backend 2
  "^softshape experiment: option --backend: value 'hardware': expected one of sim, virtual, devices$"
  experiment SI --backend hardware)
softshape_cli_test(usage_bad_tune_path 2
  "^softshape tune: option --path: value 'direct': expected torque or stack$"
  tune --robot sv1 --path direct)
softshape_cli_test(usage_simulate_bad_path 2
  "^softshape simulate: option --path: value 'direct': expected torque or stack$"
  simulate --path direct --target 0,0,0)
softshape_cli_test(usage_simulate_no_config 2
  "^softshape simulate: unknown option '--config'"
  simulate --config run.yaml --target 0,0,0)
softshape_cli_test(usage_flag_without_effect 2
  "^softshape experiment: option --python: has no effect with --no-plots$"
  experiment SI --no-plots --python /usr/bin/python3)
# simulate's defaults (README): robot sv2, controller pidplus (kp=10,kd=1,ki=5), stack path, 100 Hz.
softshape_cli_test(simulate_defaults 0
  "^softshape simulate: robot sv2, controller pidplus, path stack, rosenbrock \\(rtol 1e-05\\), 0.5 s at 100 Hz, 51 ticks$"
  simulate --target 0.2,0,0 --duration 0.5)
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

# `softshape metrics LOG`: the settling times it computes from a log written by `simulate --out`
# equal those simulate printed (metrics_matches_simulate.sh), one step and two steps, both paths.
set(metrics_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_metrics)
file(MAKE_DIRECTORY ${metrics_dir})
add_test(NAME cli.metrics_matches_simulate_stack
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/metrics_matches_simulate.sh ${cli} ${metrics_dir}/stack.csv
          --robot sv2 --target 0.2,0,0 --duration 1)
set_tests_properties(cli.metrics_matches_simulate_stack PROPERTIES LABELS integration
  FIXTURES_SETUP cli_metrics_log)
add_test(NAME cli.metrics_matches_simulate_two_steps_torque
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/metrics_matches_simulate.sh ${cli} ${metrics_dir}/two_torque.csv
          --spec ${CMAKE_CURRENT_SOURCE_DIR}/two_step_sv1_spec.yaml --path torque)
add_test(NAME cli.metrics_matches_simulate_two_steps_stack
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/metrics_matches_simulate.sh ${cli} ${metrics_dir}/two_stack.csv
          --spec ${CMAKE_CURRENT_SOURCE_DIR}/two_step_sv1_spec.yaml --path stack)
set_tests_properties(cli.metrics_matches_simulate_two_steps_torque
  cli.metrics_matches_simulate_two_steps_stack PROPERTIES LABELS integration)
softshape_cli_test(metrics_json 0 "\"settling_time\": 0\\.8[0-9]*,"
  metrics ${metrics_dir}/stack.csv --json)
softshape_cli_test(metrics_robot_override 0
  "^softshape metrics: --robot sv1 overrides the log's robot sv2$"
  metrics ${metrics_dir}/stack.csv --robot sv1)
set_tests_properties(cli.metrics_json cli.metrics_robot_override PROPERTIES
  FIXTURES_REQUIRED cli_metrics_log)
softshape_cli_test(metrics_no_robot 2
  "^softshape metrics: .*no_sidecar\\.csv: which robot\\? give --robot, or a sidecar .*no_sidecar\\.csv\\.json with a \"robot\" key$"
  metrics ${CMAKE_CURRENT_SOURCE_DIR}/no_sidecar.csv)
softshape_cli_test(metrics_old_format_log 2
  "^softshape metrics: .*old_format_sv1\\.csv: no column 'ref_S1_dx' \\(robot 'sv1'\\)"
  metrics ${CMAKE_CURRENT_SOURCE_DIR}/old_format_sv1.csv)
softshape_cli_test(metrics_missing_log 2
  "^softshape metrics: .*does_not_exist\\.csv: cannot read"
  metrics ${metrics_dir}/does_not_exist.csv)

# The same case through `simulate --spec` and through `experiment` writes the same log, bit for
# bit, on both control paths (the spec has sensor noise, so the case seeds must agree too).
foreach(path torque stack)
  add_test(NAME cli.simulate_matches_experiment_${path}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/simulate_matches_experiment.sh ${cli}
            ${CMAKE_CURRENT_SOURCE_DIR}/noisy_sv1_spec.yaml ${path}
            ${CMAKE_CURRENT_BINARY_DIR}/cli_same_log_${path})
  set_tests_properties(cli.simulate_matches_experiment_${path} PROPERTIES LABELS integration)
endforeach()

# A log of the real `softshape simulate --out` (stack path, SV2, 1 s) reads with plain
# pandas.read_csv and numpy.genfromtxt (tests/apps/test_simulate_log_python.py).
set(sim_python_log ${CMAKE_CURRENT_BINARY_DIR}/cli_python/simulate.csv)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cli_python)
add_test(NAME cli.python_simulate_log_write
  COMMAND ${cli} simulate --robot sv2 --path stack --target 0.2,0,0 --duration 1
          --out ${sim_python_log})
set_tests_properties(cli.python_simulate_log_write PROPERTIES
  FIXTURES_SETUP cli_python_log LABELS integration)
add_test(NAME cli.python_simulate_log
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_simulate_log_python.py
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli.python_simulate_log PROPERTIES
  FIXTURES_REQUIRED cli_python_log LABELS integration
  ENVIRONMENT "SOFTSHAPE_SIM_LOG=${sim_python_log}")
# The thesis's hardware gains (Tables VI/VII) as specs on the rig's path; here on the simulated robot.
foreach(variant 1 2)
  softshape_cli_test(hardware_gain_spec_m${variant} 0 "6 cases \\(0 failed\\)"
    experiment ${PROJECT_SOURCE_DIR}/experiments/m${variant}_si_hardware.yaml --no-plots --no-logs
    --out ${CMAKE_CURRENT_BINARY_DIR}/hardware_gain_spec_m${variant})
endforeach()

# Nothing absurd accepted (docs/model.md §8): a state outside the model's validity domain or an
# implausible robot parameter is bad input (exit 2).
softshape_cli_test(model_refuses_absurd_bending 2
  "^softshape model: option --q: S1\\.dx = 1e\\+200 rad: bending \\|Δ\\| = 1\\.41421e\\+200 rad of segment S1: expected \\|Δ\\| <= 2π"
  model --robot sv1 --q 1e200,1e200,1e200)
softshape_cli_test(model_refuses_negative_segment_length 2
  "^softshape model: option --q: S1\\.dL = -0\\.1 m: length L0 \\+ δL = -0\\.005 m of segment S1: expected 0\\.0095\\.\\.0\\.95 m"
  model --robot sv1 --q 0,0,-0.1)
softshape_cli_test(model_refuses_absurd_velocity 2
  "^softshape model: option --qdot: the terms at q̇ = \\(S1\\.dx 1e\\+200, S1\\.dy 0, S1\\.dL 0\\) are not finite"
  model --robot sv1 --qdot 1e200,0,0)
softshape_cli_test(model_refuses_absurd_radius 2
  "absurd_radius_sv1\\.yaml:12:13: field 'segments\\[0\\]\\.radius': value 1e200 m: expected a length in 0\\.0001\\.\\.1 m \\(plausible range"
  model --robot ${CMAKE_CURRENT_SOURCE_DIR}/absurd_radius_sv1.yaml)
softshape_cli_test(simulate_refuses_absurd_radius 2
  "field 'segments\\[0\\]\\.radius': value 1e200 m"
  simulate --robot ${CMAKE_CURRENT_SOURCE_DIR}/absurd_radius_sv1.yaml --target 0,0,0)
# A run that leaves the domain (or its divergence bounds) stops as diverged, exit 1, naming the
# coordinate, the bound and the whole state; an integrator failure names the state it started from.
softshape_cli_test(simulate_high_gain_stops_outside_the_domain 1
  "^softshape simulate: diverged at t = 0\\.010 s: S1\\.dx = [0-9.]+ rad: bending .*expected \\|Δ\\| <= 2π.*. state q = \\(S1\\.dx [0-9.]+, S1\\.dy 0, S1\\.dL [-0-9.e]+\\), q̇ = \\(S1\\.dx"
  simulate --robot sv1 --controller pd --gains kp=1e6,kd=1 --path torque --target 0.2,0,0
  --duration 1)
softshape_cli_test(simulate_shrinking_segment_stops 1
  "^softshape simulate: diverged at t = [0-9.]+ s: S1\\.dL = -0\\.0[0-9]+ m: beyond the divergence bound \\|S1\\.dL\\| <= 0\\.0475 m \\(unstable\\). state q = \\("
  simulate --robot sv1 --target 0,0,-1 --path torque)
softshape_cli_test(experiment_case_stops_outside_the_domain 1
  "diverged: diverged at t = 0\\.010 s: S1\\.dx = [0-9.]+ rad: bending .*validity domain.*. state q = \\(S1\\.dx"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/high_gain_sv1_spec.yaml --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/high_gain_spec)
softshape_cli_test(simulate_integrator_failure_names_the_state 1
  "integrator failure \\(non-finite state\\) in the hold from t = 0\\.000 s. state at its start q = \\(S1\\.dx 0, S1\\.dy 0, S1\\.dL 0\\)"
  simulate --robot sv1 --controller pd --gains kp=1e6,kd=1 --path torque --target 0.2,0,0
  --integrator rk4 --duration 1)
