# GitLab CI: a CMake project whose tests run under ctest (subset by -R, start order by cost data;
# see github-actions-ctest.yml). CI/CD variables: QPRIO_SERVER, QPRIO_TOKEN. The job image needs
# cmake, the project's toolchain and qprio on PATH (see gitlab-ci-pytest.yml for such an image).
ctest:
  image: registry.example.com/ci/cmake-qprio:bookworm
  variables:
    QPRIO_PROJECT: $CI_PROJECT_PATH_SLUG
  script:
    - cmake -S . -B build && cmake --build build -j2
    - ctest --test-dir build -N | sed -n -e 's/ (Disabled)$//' -e 's/^ *Test *#[0-9]*: //p' > tests.txt
    - qprio prioritize --id-format ctest --cycle "$CI_JOB_ID" --tests-from tests.txt --format lines > order.txt
    - qprio prioritize --id-format ctest --tests-from order.txt --format ctest-regex --time-budget 10m > regex.txt
    - mkdir -p build/Testing/Temporary
    - awk -v n="$(wc -l < order.txt)" '{print $0, 1, n - NR + 1}' order.txt > build/Testing/Temporary/CTestCostData.txt
    - ctest --test-dir build -j2 -R "$(cat regex.txt)" --output-junit "$CI_PROJECT_DIR/ctest.xml" --output-on-failure
  after_script:
    - qprio record --id-format ctest --cycle "$CI_JOB_ID" ctest.xml
  artifacts:
    when: always
    reports:
      junit: ctest.xml
