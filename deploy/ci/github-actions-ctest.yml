# GitHub Actions: a CMake project whose tests run under ctest. ctest takes a subset (-R regex) and
# starts parallel tests in the order of its cost data, so qprio's order is applied through both:
# the time budget picks which tests run, the cost file decides which start first.
# Secrets/variables: QPRIO_SERVER, QPRIO_TOKEN. qprio on PATH as in github-actions-pytest.yml.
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
      - name: Put qprio on PATH
        run: |
          mkdir -p "$RUNNER_TEMP/bin"
          cat > "$RUNNER_TEMP/bin/qprio" <<'SH'
          #!/bin/sh
          exec docker run --rm -i --network host -v "$PWD:$PWD" -w "$PWD" \
            -e QPRIO_SERVER -e QPRIO_PROJECT -e QPRIO_TOKEN --entrypoint qprio qprio:latest "$@"
          SH
          chmod +x "$RUNNER_TEMP/bin/qprio"
          echo "$RUNNER_TEMP/bin" >> "$GITHUB_PATH"
      - run: cmake -S . -B build && cmake --build build -j2
      - name: Order the tests
        run: |
          ctest --test-dir build -N | sed -n -e 's/ (Disabled)$//' -e 's/^ *Test *#[0-9]*: //p' > tests.txt
          qprio prioritize --id-format ctest --cycle "$QPRIO_CYCLE" --tests-from tests.txt --format lines > order.txt
          qprio prioritize --id-format ctest --tests-from order.txt --format ctest-regex --time-budget 10m > regex.txt
          mkdir -p build/Testing/Temporary
          awk -v n="$(wc -l < order.txt)" '{print $0, 1, n - NR + 1}' order.txt > build/Testing/Temporary/CTestCostData.txt
      - name: Run the tests
        run: ctest --test-dir build -j2 -R "$(cat regex.txt)" --output-junit "$PWD/ctest.xml" --output-on-failure
      - name: Record the results, also when the tests failed
        if: always()
        run: qprio record --id-format ctest --cycle "$QPRIO_CYCLE" ctest.xml
