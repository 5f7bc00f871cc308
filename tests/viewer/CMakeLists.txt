softshape_add_test(viewer_test SOURCES viewer_test.cpp
  LIBS softshape::viewer softshape::kinematics softshape::runlog LABELS unit)

# The commands that write pages: exit codes and messages (tests/apps/expect_exit.sh).
# (Only with three.js: without it every page command says so instead.)
if(NOT TARGET softshape OR NOT SOFTSHAPE_THREE_JS OR NOT SOFTSHAPE_ORBIT_CONTROLS_JS)
  return()
endif()
set(cli $<TARGET_FILE:softshape>)
set(expect sh ${PROJECT_SOURCE_DIR}/tests/apps/expect_exit.sh)
set(view_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_view)
file(MAKE_DIRECTORY ${view_dir})
add_test(NAME cli.view_missing_log
  COMMAND ${expect} 2 "softshape view: ${view_dir}/none.csv: cannot read the log"
          ${cli} view ${view_dir}/none.csv)
add_test(NAME cli.view_bad_rate
  COMMAND ${expect} 2 "option --rate: value '0': expected a number in 1..200 Hz"
          ${cli} view ${view_dir}/none.csv --rate 0)
add_test(NAME cli.simulate_viewer_needs_out
  COMMAND ${expect} 2 "option --viewer: needs --out" ${cli} simulate --robot sv1 --target 0.2,0,0
          --duration 0.5 --viewer)
# simulate --viewer writes run.html beside run.csv; view refuses to replace it without --force.
add_test(NAME cli.simulate_viewer_then_view
  COMMAND sh -c "'${cli}' simulate --robot sv1 --target 0.2,0,0 --duration 1 --out '${view_dir}/run.csv' --force --viewer && test -s '${view_dir}/run.html' && '${cli}' view '${view_dir}/run.csv'; echo exit=$?")
set_tests_properties(cli.simulate_viewer_then_view PROPERTIES
  PASS_REGULAR_EXPRESSION "viewer written to .*run.html.*run.html: exists; give --force.*exit=2")
add_test(NAME cli.view_run_frames
  COMMAND ${expect} 0 "-> ${view_dir}/run10.html \\(1 case, 11 frames"
          ${cli} view ${view_dir}/run.csv --rate 10 --out ${view_dir}/run10.html --force)
set_tests_properties(cli.simulate_viewer_then_view PROPERTIES FIXTURES_SETUP viewer_run)
set_tests_properties(cli.view_run_frames PROPERTIES FIXTURES_REQUIRED viewer_run)
set_tests_properties(cli.view_missing_log cli.view_bad_rate cli.simulate_viewer_needs_out
  cli.simulate_viewer_then_view cli.view_run_frames PROPERTIES LABELS integration)
