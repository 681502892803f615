# GitLab CI: a CMake project whose tests run under ctest (subset by -R, start order through ctest's
# cost file, which only parallel ctest follows; see github-actions-ctest.yml). CI/CD variables:
# QPRIO_SERVER, QPRIO_TOKEN. The job image needs cmake, the project's toolchain, git and qprio on PATH.
# In a merge request pipeline the change since its diff base goes along (docs/CI.md, "The change under
# test"); GIT_DEPTH 0 gives the clone the history down to the merge base. Elsewhere the variable is
# empty and no change is sent; a git failure is one warning, never a failed job.
ctest:
  image: registry.example.com/ci/cmake-qprio:bookworm
  variables:
    QPRIO_PROJECT: $CI_PROJECT_PATH_SLUG
    QPRIO_CYCLE: $CI_JOB_ID
    GIT_DEPTH: 0
  script:
    - cmake -S . -B build && cmake --build build -j2
    - ctest --test-dir build -N | sed -n -e 's/ (Disabled)$//' -e 's/^ *Test *#[0-9]*: //p' > tests.txt
    - qprio prioritize --changed-since "$CI_MERGE_REQUEST_DIFF_BASE_SHA" --id-format ctest --tests-from tests.txt --time-budget 10m --format ctest-regex --ctest-cost-file build/Testing/Temporary/CTestCostData.txt > regex.txt
    - ctest --test-dir build -j2 -R "$(cat regex.txt)" --output-junit "$CI_PROJECT_DIR/ctest.xml" --output-on-failure
  after_script:
    - qprio record --id-format ctest ctest.xml
  artifacts:
    when: always
    reports:
      junit: ctest.xml
