# GitHub Actions: run a pytest suite in the order qpriod suggests and record the results, with the
# qprio pytest plugin (the package client/pytest/qprio_pytest/; `cmake --install` puts it in
# <prefix>/share/qprio/pytest). pytest's own exit status and collection are never changed: a module
# that fails to import still fails the job; qpriod down or slow costs one warning line.
# On a pull request the plugin sends the change since origin/$GITHUB_BASE_REF (docs/CI.md, "The change
# under test"), which needs the history down to the merge base: fetch-depth 0.
# Secrets/variables: QPRIO_SERVER (e.g. http://qprio.internal:8080), QPRIO_TOKEN.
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
        with:
          fetch-depth: 0  # the merge base with the pull request's base branch, for the change list
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: pip install -r requirements.txt pytest
      - name: Get the qprio plugin (one package, Python standard library only)
        run: |
          mkdir -p "$RUNNER_TEMP/qprio"
          curl -fsSL "$QPRIO_PLUGIN_URL" | tar -xz -C "$RUNNER_TEMP/qprio"
          echo "PYTHONPATH=$RUNNER_TEMP/qprio" >> "$GITHUB_ENV"
        env:
          # Wherever your qprio install serves the plugin package from, as a tarball made with
          #   tar -czf qprio-pytest.tgz -C <prefix>/share/qprio/pytest qprio_pytest
          QPRIO_PLUGIN_URL: ${{ vars.QPRIO_PLUGIN_URL }}
      - name: Run the tests in qpriod's order and record them (also when they fail)
        # --qprio-group module keeps each module's tests together (module fixtures set up once).
        run: pytest -p no:randomly -p qprio_pytest --qprio-group module
