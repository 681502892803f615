# GitHub Actions: run a pytest suite in the order qpriod suggests, then record the results.
# Secrets/variables: QPRIO_SERVER (e.g. http://qprio.internal:8080), QPRIO_TOKEN.
# qprio runs from the qprio image (Dockerfile in this repository); any machine with the binary
# and the libraries in deploy/runtime-packages.txt can run it directly instead.
name: tests
on: [push, pull_request]

jobs:
  pytest:
    runs-on: ubuntu-latest
    env:
      QPRIO_SERVER: ${{ vars.QPRIO_SERVER }}
      QPRIO_TOKEN: ${{ secrets.QPRIO_TOKEN }}
      QPRIO_PROJECT: ${{ github.repository_owner }}.${{ github.event.repository.name }}
      # One cycle per attempt: a re-run posts new results under a new id instead of a conflict.
      QPRIO_CYCLE: ${{ github.run_id }}.${{ github.run_attempt }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: pip install -r requirements.txt pytest
      - name: Put qprio on PATH (runs the CLI inside the qprio image, on this checkout)
        run: |
          mkdir -p "$RUNNER_TEMP/bin"
          cat > "$RUNNER_TEMP/bin/qprio" <<'SH'
          #!/bin/sh
          exec docker run --rm -i --network host -v "$PWD:$PWD" -w "$PWD" \
            -e QPRIO_SERVER -e QPRIO_PROJECT -e QPRIO_TOKEN --entrypoint qprio qprio:latest "$@"
          SH
          chmod +x "$RUNNER_TEMP/bin/qprio"
          echo "$RUNNER_TEMP/bin" >> "$GITHUB_PATH"
      - name: Order the tests (never fails the job: without qpriod it prints the collected order)
        run: |
          pytest --collect-only -q | grep '::' > tests.txt
          qprio prioritize --id-format pytest --cycle "$QPRIO_CYCLE" --tests-from tests.txt --format pytest > order.txt
      - name: Run the tests in that order
        run: pytest -p no:randomly --junitxml=report.xml $(cat order.txt)
      - name: Record the results, also when the tests failed
        if: always()
        run: qprio record --id-format pytest --cycle "$QPRIO_CYCLE" report.xml
