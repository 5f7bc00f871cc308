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
