# GitLab CI: a CMake project whose tests run under ctest (subset by -R, start order through ctest's
# cost file, which only parallel ctest follows; see github-actions-ctest.yml). CI/CD variables:
# QPRIO_SERVER, QPRIO_TOKEN. The job image needs cmake, the project's toolchain and qprio on PATH.
ctest:
  image: registry.example.com/ci/cmake-qprio:bookworm
  variables:
    QPRIO_PROJECT: $CI_PROJECT_PATH_SLUG
    QPRIO_CYCLE: $CI_JOB_ID
  script:
    - cmake -S . -B build && cmake --build build -j2
    - ctest --test-dir build -N | sed -n -e 's/ (Disabled)$//' -e 's/^ *Test *#[0-9]*: //p' > tests.txt
    - qprio prioritize --id-format ctest --tests-from tests.txt --time-budget 10m --format ctest-regex --ctest-cost-file build/Testing/Temporary/CTestCostData.txt > regex.txt
    - ctest --test-dir build -j2 -R "$(cat regex.txt)" --output-junit "$CI_PROJECT_DIR/ctest.xml" --output-on-failure
  after_script:
    - qprio record --id-format ctest ctest.xml
  artifacts:
    when: always
    reports:
      junit: ctest.xml
