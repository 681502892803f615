# GitHub Actions: a CMake project whose tests run under ctest. ctest takes a subset (-R regex) and,
# run in parallel (-j), starts the previously failed tests first and then the others by decreasing
# cost from build/Testing/Temporary/CTestCostData.txt; serial ctest ignores that file (CMake 3.25),
# so run with -j2 or more. `qprio prioritize --ctest-cost-file` merges its order into that file and
# keeps ctest's own failed-test section. Every output of prioritize selects at least one test; when
# it cannot select (no qpriod, a regex too big) it prints "." (every test), never an empty regex.
# On a pull request the change since its base goes along (docs/CI.md, "The change under test"): the
# checkout needs the history down to the merge base (fetch-depth: 0); without it qprio warns once
# and orders without the change. The qprio image has no git, so with the image git runs on the
# runner and qprio reads its list (--changed-files); with a local qprio build on PATH use
# --changed-since "${GITHUB_BASE_REF:+origin/$GITHUB_BASE_REF}" instead.
# Secrets/variables: QPRIO_SERVER, QPRIO_TOKEN. qprio on PATH (the qprio image or a local build).
name: tests
on: [push, pull_request]

jobs:
  ctest:
    runs-on: ubuntu-latest
    env:
      QPRIO_SERVER: ${{ vars.QPRIO_SERVER }}
      QPRIO_TOKEN: ${{ secrets.QPRIO_TOKEN }}
      QPRIO_PROJECT: ${{ github.repository_owner }}.${{ github.event.repository.name }}
      QPRIO_CYCLE: ${{ github.run_id }}.${{ github.run_attempt }}
    steps:
      - uses: actions/checkout@v4
        with:
          fetch-depth: 0  # the merge base with the pull request's base branch, for the change list
      - name: Put qprio on PATH
        run: |
          mkdir -p "$RUNNER_TEMP/bin"
          cat > "$RUNNER_TEMP/bin/qprio" <<'SH'
          #!/bin/sh
          exec docker run --rm -i --network host -v "$PWD:$PWD" -w "$PWD" \
            -e QPRIO_SERVER -e QPRIO_PROJECT -e QPRIO_TOKEN -e QPRIO_CYCLE --entrypoint qprio qprio:latest "$@"
          SH
          chmod +x "$RUNNER_TEMP/bin/qprio"
          echo "$RUNNER_TEMP/bin" >> "$GITHUB_PATH"
      - run: cmake -S . -B build && cmake --build build -j2
      - name: Order the tests (a subset for the budget, the start order in ctest's cost file)
        run: |
          ctest --test-dir build -N | sed -n -e 's/ (Disabled)$//' -e 's/^ *Test *#[0-9]*: //p' > tests.txt
          # The pull request's changed files (on a push, or when git fails, an empty list: no change).
          : > changed.txt
          if [ -n "${GITHUB_BASE_REF:-}" ]; then git diff --name-only "origin/$GITHUB_BASE_REF...HEAD" > changed.txt || : > changed.txt; fi
          qprio prioritize --id-format ctest --tests-from tests.txt --changed-files changed.txt --time-budget 10m --format ctest-regex --ctest-cost-file build/Testing/Temporary/CTestCostData.txt > regex.txt
      - name: Run the tests
        run: ctest --test-dir build -j2 -R "$(cat regex.txt)" --output-junit "$PWD/ctest.xml" --output-on-failure
      - name: Record the results, also when the tests failed
        if: always()
        run: qprio record --id-format ctest ctest.xml
