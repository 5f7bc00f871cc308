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
  PASS_REGULAR_EXPRESSION "option --q: item 'x' of '0.3,x,0,0,0' is not a finite decimal number")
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
  "^softshape tune: option --duration: value 'abc': expected a number in 0..1e\\+06 s \\(> 0\\)$"
  tune --duration abc)
softshape_cli_test(usage_non_numeric_seed 2
  "^softshape simulate: option --seed: value 'x1': expected an integer in 0..9007199254740991 \\(53 bits\\)$"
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
# The kernels' instruction set: the build's, or (runtime dispatch) one of the ISA levels. The "."
# after the hash stands for the ";" (a list separator in CMake).
if(SOFTSHAPE_NATIVE)
  set(isa_regex "native")
elseif(SOFTSHAPE_RUNTIME_DISPATCH)
  set(isa_regex "x86-64(-v3|-v4)?")
else()
  set(isa_regex "baseline")
endif()
softshape_cli_test(version 0
  "^softshape ${PROJECT_VERSION} \\(git ${hash_regex}. dynamics kernels: ${isa_regex}\\)$" --version)
softshape_cli_test(experiment_spec_robot_override 0
  "^--robot sv2 overrides the spec's robot sv1$"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --robot sv2 --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_spec_overrides --force)
softshape_cli_test(experiment_spec_path_override 0
  "^--path stack overrides the spec's control path torque$"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --path stack --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_spec_overrides --force)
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
set_tests_properties(cli.metrics_matches_simulate_two_steps_torque PROPERTIES
  FIXTURES_SETUP cli_metrics_two_log)
# JSON: a settled coordinate has its settling time; one that has not settled within 1 s (S1.dx,
# still beyond the ±2 % band around its target) has null.
softshape_cli_test(metrics_json 0 "\"settling_time\": null,"
  metrics ${metrics_dir}/stack.csv --json)
softshape_cli_test(metrics_json_settled 0 "\"settling_time\": 0\\.[1-9][0-9]*,"
  metrics ${metrics_dir}/two_torque.csv --json)
set_tests_properties(cli.metrics_json_settled PROPERTIES FIXTURES_REQUIRED cli_metrics_two_log)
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
          --out ${sim_python_log} --force)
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
    --out ${CMAKE_CURRENT_BINARY_DIR}/hardware_gain_spec_m${variant} --force)
endforeach()

# Outputs: an existing result is refused unless --force, and --force replaces it as a whole (no
# file of the earlier run is left beside the new one); a write failure exits 4 naming the path.
add_test(NAME cli.experiment_overwrite_policy
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/experiment_overwrite.sh ${cli}
          ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml ${CMAKE_CURRENT_BINARY_DIR}/cli_overwrite)
set_tests_properties(cli.experiment_overwrite_policy PROPERTIES LABELS integration)
# SIGTERM during a campaign: the running case finishes, the rest are not run, the report says
# which cases completed ("complete": false), every listed log reads back, exit status 3.
add_test(NAME cli.experiment_signal
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/experiment_signal.sh ${cli}
          ${CMAKE_CURRENT_SOURCE_DIR}/long_sv1_spec.yaml ${CMAKE_CURRENT_BINARY_DIR}/cli_signal)
set_tests_properties(cli.experiment_signal PROPERTIES LABELS integration)
# A full filesystem (a 16 KiB tmpfs in a private mount namespace; skipped where none can be made).
add_test(NAME cli.full_disk
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/full_disk.sh ${cli}
          ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml ${CMAKE_CURRENT_BINARY_DIR}/cli_full_disk)
set_tests_properties(cli.full_disk PROPERTIES LABELS integration SKIP_RETURN_CODE 77)
# Numbers: decimal only, every comma separates two items, seeds in 0..2^53-1, long input cut short.
softshape_cli_test(usage_trailing_comma 2
  "^softshape simulate: option --target: item '' of '0.1,0,0,' is not a finite decimal number$"
  simulate --robot sv1 --target 0.1,0,0, --duration 0.1)
softshape_cli_test(usage_hex_number 2
  "^softshape simulate: option --target: item '0x1' of '0x1,0,0' is not a finite decimal number$"
  simulate --robot sv1 --target 0x1,0,0 --duration 0.1)
softshape_cli_test(usage_hex_duration 2
  "^softshape simulate: option --duration: value '0x10': expected a number in 0..1e\\+06 s \\(> 0\\)$"
  simulate --robot sv1 --target 0.1,0,0 --duration 0x10)
softshape_cli_test(usage_negative_seed 2
  "^softshape simulate: option --seed: value '-1': expected an integer in 0..9007199254740991 \\(53 bits\\)$"
  simulate --robot sv1 --target 0.1,0,0 --seed -1)
softshape_cli_test(usage_empty_vector 2
  "^softshape model: option --q: item '' of ',' is not a finite decimal number$"
  model --robot sv1 --q ,)
softshape_cli_test(usage_long_value_is_cut 2
  "^softshape simulate: option --duration: value '1111111111111111111111111111111111111111…': expected"
  simulate --robot sv1 --target 0.1,0,0
  --duration 11111111111111111111111111111111111111111111111111111111111111111111111111111111)
softshape_cli_test(simulate_out_not_a_file 2
  "^softshape simulate: option --out: /dev/full: exists and is not a regular file$"
  simulate --robot sv1 --target 0.1,0,0 --duration 0.1 --out /dev/full)
# simulate --out: an existing log is refused without --force and replaced with it.
set(overwrite_log ${CMAKE_CURRENT_BINARY_DIR}/cli_overwrite_simulate.csv)
file(WRITE ${overwrite_log} "t\n0\n")
softshape_cli_test(simulate_out_exists 2
  "^softshape simulate: option --out: .*cli_overwrite_simulate\\.csv: exists. give --force to replace it"
  simulate --robot sv1 --target 0.1,0,0 --duration 0.1 --out ${overwrite_log})
softshape_cli_test(simulate_out_force 0 "log written to .*cli_overwrite_simulate\\.csv"
  simulate --robot sv1 --target 0.1,0,0 --duration 0.1 --out ${overwrite_log} --force)
set_tests_properties(cli.simulate_out_force PROPERTIES DEPENDS cli.simulate_out_exists)
# identify: the log's robot, bounded reads.
softshape_cli_test(identify_other_robot 2
  "^softshape identify: log file '.*stack\\.csv': recorded on robot 'sv2' .*not on 'sv1'"
  identify --robot sv1 --log ${metrics_dir}/stack.csv)
set_tests_properties(cli.identify_other_robot PROPERTIES FIXTURES_REQUIRED cli_metrics_log)
softshape_cli_test(identify_dev_zero 2
  "^softshape identify: /dev/zero: cannot read the log: not a regular file$"
  identify --robot sv1 --log /dev/zero)
# A spec that does not fit its robot is bad input (exit 2, file:line:col), for experiment and simulate.
softshape_cli_test(experiment_wrong_target_length 2
  "wrong_target_length_spec\\.yaml:5:25: field 'reference\\[0\\]\\.target': 2 entries: expected 3 entries \\(S1\\.dx, S1\\.dy, S1\\.dL of sv1\\)$"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/wrong_target_length_spec.yaml --no-plots
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_wrong_target)
softshape_cli_test(simulate_wrong_target_length 2
  "wrong_target_length_spec\\.yaml:5:25: field 'reference\\[0\\]\\.target': 2 entries"
  simulate --spec ${CMAKE_CURRENT_SOURCE_DIR}/wrong_target_length_spec.yaml)
softshape_cli_test(run_duration_bounded 2
  "^softshape run: option --duration: value '1e300': expected a number in 0..1e\\+06 s \\(> 0\\)$"
  run --virtual --target 0.1,0,0 --duration 1e300)
# softshape emulate refuses out-of-range fault specs and latencies before it starts any device.
softshape_cli_test(emulate_rejects_probability_above_one 2
  "^softshape emulate: option --faults: item 'crc=5': crc probability '5': expected a number in 0\\.\\.1$"
  emulate --faults crc=5)
softshape_cli_test(emulate_rejects_negative_probability 2
  "item 'crc=-1': crc probability '-1': expected a number in 0\\.\\.1" emulate --faults crc=-1)
softshape_cli_test(emulate_rejects_nan_probability 2
  "item 'crc=nan': crc probability 'nan': expected a number in 0\\.\\.1" emulate --faults crc=nan)
softshape_cli_test(emulate_rejects_infinite_probability 2
  "item 'drop=inf': drop probability 'inf': expected a number in 0\\.\\.1" emulate --faults drop=inf)
softshape_cli_test(emulate_rejects_trailing_garbage 2
  "item 'late=0\\.5x': late probability '0\\.5x': expected a number in 0\\.\\.1"
  emulate --faults late=0.5x)
softshape_cli_test(emulate_rejects_imu_probability_above_one 2
  "item 'imu-overrun=1\\.5': imu-overrun probability '1\\.5': expected a number in 0\\.\\.1"
  emulate --faults imu-overrun=1.5)
softshape_cli_test(emulate_rejects_motor_id_above_252 2
  "item 'silent=300@1': silent motor ID '300': expected an integer in 0\\.\\.252"
  emulate --faults silent=300@1)
softshape_cli_test(emulate_rejects_motor_id_253 2
  "item 'overload=253': overload motor ID '253': expected an integer in 0\\.\\.252"
  emulate --faults overload=253)
softshape_cli_test(emulate_rejects_negative_fault_time 2
  "item 'silent=1@-2': silent time '-2': expected a number of seconds in 0\\.\\.86400"
  emulate --faults silent=1@-2)
softshape_cli_test(emulate_rejects_nan_fault_time 2
  "item 'overload=2@nan': overload time 'nan': expected a number of seconds in 0\\.\\.86400"
  emulate --faults overload=2@nan)
softshape_cli_test(emulate_rejects_negative_seed 2
  "item 'seed=-1': seed '-1': expected an integer in 0\\.\\.18446744073709551615"
  emulate --faults seed=-1)
softshape_cli_test(emulate_rejects_negative_usb_latency 2
  "option --usb-latency-ms: value '-1': expected a number in 0\\.\\.1000 ms"
  emulate --usb-latency-ms -1)
softshape_cli_test(emulate_rejects_nan_usb_latency 2
  "option --usb-latency-ms: value 'nan': expected a number in 0\\.\\.1000 ms"
  emulate --usb-latency-ms nan)
softshape_cli_test(emulate_rejects_imu_latency_above_max 2
  "option --imu-latency-ms: value '2000': expected a number in 0\\.\\.1000 ms"
  emulate --imu-latency-ms 2000)
# An accepted spec would start the emulators until Ctrl-C: bound the wait.
foreach(t probability_above_one negative_probability nan_probability infinite_probability
          trailing_garbage imu_probability_above_one motor_id_above_252 motor_id_253
          negative_fault_time nan_fault_time negative_seed negative_usb_latency nan_usb_latency
          imu_latency_above_max)
  set_tests_properties(cli.emulate_rejects_${t} PROPERTIES TIMEOUT 20)
endforeach()

# `softshape run` on the emulated rig: its exit statuses (docs/rig.md "Exit status").
set(rig_run_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_rig_run)
file(MAKE_DIRECTORY ${rig_run_dir})
softshape_cli_test(rig_run_completes 0 "^  torque off confirmed: yes$"
  run --virtual --passive-target 0.2,0 --duration 0.3 --out ${rig_run_dir}/completed.csv --force)
# An --out that cannot be written is refused before any device (here: the emulators) starts.
softshape_cli_test(rig_run_unwritable_out 2
  "^softshape run: option --out: log '${rig_run_dir}/no_such_folder/x.csv': cannot be written"
  run --virtual --passive-target 0.2,0 --duration 0.3 --out ${rig_run_dir}/no_such_folder/x.csv)
set_tests_properties(cli.rig_run_unwritable_out PROPERTIES FAIL_REGULAR_EXPRESSION "emulated rig")
# A log that fails while the rig runs (a full disk): full_disk.sh. A device or a link to one is not
# a log file: refused before anything starts.
file(CREATE_LINK /dev/full ${rig_run_dir}/full.csv SYMBOLIC)
softshape_cli_test(rig_run_out_is_a_device 2
  "^softshape run: option --out: .*full.csv: exists and is not a regular file$"
  run --virtual --passive-target 0.2,0 --duration 5 --out ${rig_run_dir}/full.csv)
set_tests_properties(cli.rig_run_out_is_a_device PROPERTIES FAIL_REGULAR_EXPRESSION "emulated rig")
# An earlier run's log is refused unless --force.
file(WRITE ${rig_run_dir}/earlier.csv "t\n0\n")
softshape_cli_test(rig_run_out_exists 2
  "^softshape run: option --out: .*earlier.csv: exists. give --force to replace it"
  run --virtual --passive-target 0.2,0 --duration 5 --out ${rig_run_dir}/earlier.csv)
foreach(sig INT TERM)
  add_test(NAME cli.rig_run_interrupted_by_sig${sig}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_interrupted.sh ${cli}
            ${rig_run_dir}/interrupted_${sig}.csv ${sig})
  set_tests_properties(cli.rig_run_interrupted_by_sig${sig} PROPERTIES LABELS integration)
endforeach()
# Every fault of docs/rig.md "Faults", injected from the run command (timed from the loop's start):
# the exit status, the reaction (torque off at once or after the ramp-down), a complete log.
# Fields (separated by ~): name, exit status, reaction, torque-off read-back confirmed, report
# pattern (grep -E), fault items.
set(rig_fault_cases
  "motor_silent~1~at-once~no~FAULT at tick [0-9]+: torque off: (consecutive bus errors|stale sensor)~silent=2@0.5"
  "motor_overload~1~at-once~yes~FAULT at tick [0-9]+: motor hardware error. ID 3: .*Overload~overload=3@0.5"
  "all_replies_dropped~1~at-once~no~FAULT at tick [0-9]+: torque off: (consecutive bus errors|stale sensor)~drop=1"
  "all_crc_corrupted~1~at-once~no~FAULT at tick [0-9]+: torque off: consecutive bus errors~crc=1"
  "imu_reset~1~at-once~yes~FAULT at tick [0-9]+: torque off: stale sensor \\(sensor 1,~imu-reset=1@0.5"
  "imu_silent~1~at-once~yes~FAULT at tick [0-9]+: torque off: stale sensor \\(sensor 0,~imu-silent=0@0.5"
  "imu_replies_lost~1~at-once~yes~FAULT at tick [0-9]+: torque off: stale sensor~imu-drop=1"
  "sparse_crc_errors~0~none~yes~bus: [0-9]+ packets, [0-9]+ timeouts, [1-9][0-9]* CRC errors~crc=0.02~seed=3"
  "late_bus_replies~0~none~yes~Overruns:[1-9]~late=0.05~seed=4"
  "imu_over_runs~0~none~yes~imu 0: [0-9]+ reads, [0-9]+ repeated samples, [1-9][0-9]* retries~imu-overrun=0.05~seed=5")
foreach(case ${rig_fault_cases})
  string(REPLACE "~" ";" fields "${case}")
  list(POP_FRONT fields name status reaction confirmed pattern)
  add_test(NAME cli.rig_fault_${name}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_faults.sh ${cli} ${rig_run_dir}/fault_${name}.csv
            ${status} ${reaction} ${confirmed} "${pattern}" ${fields})
  set_tests_properties(cli.rig_fault_${name} PROPERTIES LABELS integration RUN_SERIAL TRUE
    TIMEOUT 120)
endforeach()
# The emulated rig on a loaded machine (both cores busy): 10 of 10 five-second runs complete and
# end within 1e-3 rad of the in-process stack-path run (docs/rig.md "The emulated rig"). CI runs
# it in both builds (dev and ASan+UBSan), about 60 s each.
add_test(NAME cli.rig_run_under_load
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_under_load.sh ${cli} ${rig_run_dir}/under_load 10)
set_tests_properties(cli.rig_run_under_load PROPERTIES LABELS "integration;load"
  RUN_SERIAL TRUE TIMEOUT 300)
softshape_cli_test(rig_run_faults_need_virtual 2
  "^softshape run: options --faults, --usb-latency-ms and --imu-latency-ms: need --virtual$"
  run --devices ${CMAKE_CURRENT_SOURCE_DIR}/../../config/rig.example.yaml --target 0.1,0,0
      --faults drop=0.1)
softshape_cli_test(rig_run_rejects_bad_fault 2
  "^softshape run: option --faults: IMU index 7: expected 0\\.\\.1$"
  run --virtual --passive-target 0.2,0 --duration 1 --faults imu-reset=7@1
      --out ${rig_run_dir}/bad_fault.csv --force)
softshape_cli_test(rig_run_rejects_unknown_motor_id 2
  "^softshape run: option --faults: motor ID 9: the emulated rig has motor IDs 1, 2, 3, 4$"
  run --virtual --passive-target 0.2,0 --duration 1 --faults silent=9@1
      --out ${rig_run_dir}/bad_fault.csv --force)
softshape_cli_test(rig_run_help_lists_exit_statuses 0 "^3 interrupted by SIGINT or SIGTERM" run --help)
# The emulated rig runs in real time: these tests run alone, not beside other tests' emulators.
set_tests_properties(cli.rig_run_completes cli.full_disk
  cli.rig_run_interrupted_by_sigINT cli.rig_run_interrupted_by_sigTERM PROPERTIES RUN_SERIAL TRUE)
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
  --out ${CMAKE_CURRENT_BINARY_DIR}/high_gain_spec --force)
softshape_cli_test(simulate_integrator_failure_names_the_state 1
  "integrator failure \\(non-finite state\\) in the hold from t = 0\\.000 s. state at its start q = \\(S1\\.dx 0, S1\\.dy 0, S1\\.dL 0\\)"
  simulate --robot sv1 --controller pd --gains kp=1e6,kd=1 --path torque --target 0.2,0,0
  --integrator rk4 --duration 1)
# Every input file is read bounded: a device behind a .yaml name is refused, not read forever.
file(CREATE_LINK /dev/zero ${CMAKE_CURRENT_BINARY_DIR}/zero_spec.yaml SYMBOLIC)
softshape_cli_test(experiment_spec_is_a_device 2
  "zero_spec\\.yaml: cannot read the experiment file: not a regular file$"
  experiment ${CMAKE_CURRENT_BINARY_DIR}/zero_spec.yaml --no-plots --out ${CMAKE_CURRENT_BINARY_DIR}/cli_zero)
softshape_cli_test(run_rig_file_is_a_device 2
  "zero_spec\\.yaml: cannot read the rig file: not a regular file"
  run --devices ${CMAKE_CURRENT_BINARY_DIR}/zero_spec.yaml --target 0.1,0,0 --duration 1
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_zero_run.csv)
# emulate --dir: a stale link is replaced, the links are removed at exit.
add_test(NAME cli.emulate_links
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/emulate_links.sh ${cli} ${CMAKE_CURRENT_BINARY_DIR}/cli_emulate_links)
set_tests_properties(cli.emulate_links PROPERTIES LABELS integration)

# Named variants of a spec (`variants:`, `--variant`): the variant runs into a folder of its own
# (<out>/<robot>/<experiment>-<variant>/), the table title names it; an unknown one is refused
# naming the spec and the variants it declares.
softshape_cli_test(experiment_variant_folder 0
  "tables, logs and summary in .*/cli_variant/sv2/si-plain$"
  experiment SI --robot sv2 --variant plain --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_variant --force)
softshape_cli_test(experiment_variant_title 0
  "^SI — single set-point .* on sv2, variant plain$"
  experiment SI --robot sv2 --variant plain --no-plots --no-logs
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_variant_title --force)
softshape_cli_test(experiment_unknown_variant 2
  "^softshape experiment: experiments/m2_si\\.yaml: variant 'plian': expected one of plain, no-deadband, no-reset \\(the variants the spec declares\\)$"
  experiment SI --robot sv2 --variant plian --no-plots --out ${CMAKE_CURRENT_BINARY_DIR}/cli_variant)
softshape_cli_test(experiment_variant_of_a_spec_without_variants 2
  "tiny_sv1_spec\\.yaml: variant 'plain': the spec declares no variants"
  experiment ${CMAKE_CURRENT_SOURCE_DIR}/tiny_sv1_spec.yaml --variant plain --no-plots
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_variant)
softshape_cli_test(experiment_print_spec_with_variant 2
  "^softshape experiment: option --variant: has no effect with --print-spec$"
  experiment SI --print-spec --variant plain)
softshape_cli_test(experiment_print_spec_shows_the_variants 0
  "^  plain: \\{duration: 5\\.0, controller_defaults: \\{deadband: 0, reset_integral: false\\}\\}$"
  experiment SI --robot sv1 --print-spec)
# The base spec and a variant side by side: neither replaces the other's folder, and each
# summary.json says which variant ran (null for the spec as written).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/variant_spec.yaml
"id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 0.5
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
controllers:
  - {label: \"PID+\", law: pidplus, kp: 15, kd: 0.5, ki: 10}
variants:
  plain: {duration: 0.3, controller_defaults: {deadband: 0, reset_integral: false}}
")
set(variant_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_variant_pair)
add_test(NAME cli.experiment_variants_keep_their_own_folders
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" experiment \"$2\" --out \"$1\" --no-plots --no-logs --force && \"$0\" experiment \"$2\" --variant plain --out \"$1\" --no-plots --no-logs --force && grep -q '\"variant\": null' \"$1/sv1/t/summary.json\" && grep -q '\"duration\": 0.5' \"$1/sv1/t/summary.json\" && grep -q '\"variant\": \"plain\"' \"$1/sv1/t-plain/summary.json\" && grep -q '\"duration\": 0.3' \"$1/sv1/t-plain/summary.json\""
          ${cli} ${variant_dir} ${CMAKE_CURRENT_BINARY_DIR}/variant_spec.yaml)
set_tests_properties(cli.experiment_variants_keep_their_own_folders PROPERTIES LABELS integration)

# softshape tune --out: the tuned gains as an experiment spec that `softshape experiment` runs with
# the tuner's gains and metrics; an existing file is refused without --force (before any tuning).
add_test(NAME cli.tune_out
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tune_out.sh ${cli} ${CMAKE_CURRENT_BINARY_DIR}/cli_tune_out)
set_tests_properties(cli.tune_out PROPERTIES LABELS integration)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tune_existing.yaml "# an earlier spec\n")
softshape_cli_test(tune_out_refuses_an_existing_file 2
  "^softshape tune: option --out: .*tune_existing\\.yaml: exists. give --force to replace it"
  tune --robot sv1 --controller pdplus --out ${CMAKE_CURRENT_BINARY_DIR}/tune_existing.yaml)
softshape_cli_test(tune_rejects_an_unknown_controller_in_a_list 2
  "^softshape tune: option --controller: controller 'pdx' is unknown: expected one of .* \\(or all\\)$"
  tune --robot sv1 --controller pd,pdx)
softshape_cli_test(tune_start_gains_need_one_controller 2
  "^softshape tune: option --start-gains: give one --controller with it"
  tune --robot sv1 --controller pd,pdplus --start-gains kp=1,kd=0.1)

# softshape export LOG --mat: an existing file is refused without --force; a missing log is named.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/export_existing.mat "not a mat file\n")
softshape_cli_test(export_refuses_an_existing_mat_file 2
  "^softshape export: option --mat: .*export_existing\\.mat: exists. give --force to replace it"
  export ${CMAKE_CURRENT_SOURCE_DIR}/no_such_log.csv --mat ${CMAKE_CURRENT_BINARY_DIR}/export_existing.mat)
softshape_cli_test(export_names_a_missing_log 2
  "^softshape export: .*no_such_log\\.csv"
  export ${CMAKE_CURRENT_SOURCE_DIR}/no_such_log.csv --mat ${CMAKE_CURRENT_BINARY_DIR}/export_new.mat)
