# tests/system/weld_job_js: weld job files written by the real hpt_path_tool, checked by the tool
# itself (check) and by an independent validator, Ajv (npm, installed in this folder by
# `tools/setup.sh --with-test-tools`), against schema/weld_job.schema.json; bad job files and
# bad command lines refused naming the line and field.

hpt_add_app(NAME weld_job_write_taught_path SOURCES write_taught_path_main.cc DEPS hpt::sim_world hpt::path_store)

set(HPT_WELD_JOB_DIR "${CMAKE_CURRENT_BINARY_DIR}/weld_job")
set(HPT_WELD_JOB_RIG "${PROJECT_SOURCE_DIR}/components/models/vision/data/psvs_default_rig.yaml")
add_test(NAME weld_job_write_taught_path
  COMMAND sh -c "mkdir -p '${HPT_WELD_JOB_DIR}' && exec '$<TARGET_FILE:hpt_weld_job_write_taught_path>' '${HPT_WELD_JOB_DIR}/taught_path.csv'")
set_tests_properties(weld_job_write_taught_path PROPERTIES FIXTURES_SETUP weld_job_taught LABELS system TIMEOUT 60)

# The job of both segments, its points as a path, and the smoothed path (the closed trapezium:
# four sides, three corners inside and the closing corner at its start and end).
add_test(NAME weld_job_path_tool_job
  COMMAND hpt_path_tool job "${HPT_WELD_JOB_DIR}/taught_path.csv" "${HPT_WELD_JOB_DIR}/job.json"
          --calibration "${HPT_WELD_JOB_RIG}" --path-out "${HPT_WELD_JOB_DIR}/job_path.csv")
set_tests_properties(weld_job_path_tool_job PROPERTIES FIXTURES_REQUIRED weld_job_taught FIXTURES_SETUP weld_job_file
  PASS_REGULAR_EXPRESSION "weld job of 2 segments written" LABELS system TIMEOUT 60)
add_test(NAME weld_job_path_tool_smooth
  COMMAND hpt_path_tool smooth "${HPT_WELD_JOB_DIR}/taught_path.csv" "${HPT_WELD_JOB_DIR}/smoothed.csv")
set_tests_properties(weld_job_path_tool_smooth PROPERTIES FIXTURES_REQUIRED weld_job_taught
  PASS_REGULAR_EXPRESSION "segment 1: [0-9]+ points on 4 primitives, 5 corners put in" LABELS system TIMEOUT 60)

# The tool's own check: the checksums of the path and the rig match, the file is valid.
add_test(NAME weld_job_path_tool_check COMMAND hpt_path_tool check "${HPT_WELD_JOB_DIR}/job.json")
set_tests_properties(weld_job_path_tool_check PROPERTIES FIXTURES_REQUIRED weld_job_file
  PASS_REGULAR_EXPRESSION "psvs_default_rig.yaml: SHA-256 matches.*is a valid weld job" LABELS system TIMEOUT 60)

# Bad input: a job whose 4th point of segment 0 is faster than the travel speed, and a
# calibration file changed after the job was made, each refused (exit 2) naming what is wrong.
add_test(NAME weld_job_path_tool_check_refuses_a_bad_speed
  COMMAND sh -c "awk 'BEGIN{n=0} /\"speed_mm_s\"/ && n<4 {n++; if (n==4) sub(/\"speed_mm_s\": [0-9.e+-]+/, \"\\\"speed_mm_s\\\": 99\")} {print}' '${HPT_WELD_JOB_DIR}/job.json' > '${HPT_WELD_JOB_DIR}/bad_speed.json' && '$<TARGET_FILE:hpt_path_tool>' check '${HPT_WELD_JOB_DIR}/bad_speed.json'; test $? -eq 2")
set_tests_properties(weld_job_path_tool_check_refuses_a_bad_speed PROPERTIES FIXTURES_REQUIRED weld_job_file
  PASS_REGULAR_EXPRESSION "bad_speed.json:[0-9]+: segments\\[0\\]\\.points\\[3\\]\\.speed_mm_s: 99 is above the travel speed 10"
  LABELS system TIMEOUT 60)
add_test(NAME weld_job_path_tool_check_refuses_a_changed_calibration
  COMMAND sh -c "cd '${HPT_WELD_JOB_DIR}' && cp '${HPT_WELD_JOB_RIG}' rig.yaml && '$<TARGET_FILE:hpt_path_tool>' job taught_path.csv changed.json --segment 2 --calibration rig.yaml >/dev/null && echo '# changed' >> rig.yaml && '$<TARGET_FILE:hpt_path_tool>' check changed.json; test $? -eq 2")
set_tests_properties(weld_job_path_tool_check_refuses_a_changed_calibration PROPERTIES FIXTURES_REQUIRED weld_job_taught
  PASS_REGULAR_EXPRESSION "changed.json: rig.yaml: SHA-256 [0-9a-f]+, the job recorded [0-9a-f]+" LABELS system TIMEOUT 60)
add_test(NAME weld_job_path_tool_job_refuses_a_bad_row
  COMMAND sh -c "sed '5s/^\\([0-9]*\\),\\([0-9.]*\\),[^,]*,/\\1,\\2,1.2.3,/' '${HPT_WELD_JOB_DIR}/taught_path.csv' > '${HPT_WELD_JOB_DIR}/bad_row.csv' && '$<TARGET_FILE:hpt_path_tool>' job '${HPT_WELD_JOB_DIR}/bad_row.csv' '${HPT_WELD_JOB_DIR}/bad_row.json'; test $? -eq 2")
set_tests_properties(weld_job_path_tool_job_refuses_a_bad_row PROPERTIES FIXTURES_REQUIRED weld_job_taught
  PASS_REGULAR_EXPRESSION "bad_row.csv:5: x_mm: '1.2.3' is not a number" LABELS system TIMEOUT 60)

# The independent validator. The script exits 77 (reported as skipped) only when the npm
# packages are not installed; without `node` the test is skipped the same way.
find_program(HPT_NODE node)
if(HPT_NODE)
  add_test(NAME weld_job_js_schema_validator
    COMMAND "${HPT_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/check_weld_job.mjs" "${PROJECT_SOURCE_DIR}/schema/weld_job.schema.json"
            "${HPT_WELD_JOB_DIR}/job.json")
else()
  add_test(NAME weld_job_js_schema_validator COMMAND sh -c "echo 'SKIP: node is not installed (tools/setup.sh installs it)'; exit 77")
endif()
set_tests_properties(weld_job_js_schema_validator PROPERTIES FIXTURES_REQUIRED weld_job_file LABELS system
  SKIP_RETURN_CODE 77 TIMEOUT 120)
