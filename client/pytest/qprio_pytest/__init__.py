"""qprio_pytest: run pytest's tests in the order qpriod answers and record the results.

Load it with ``-p qprio_pytest`` and the directory holding this package on PYTHONPATH (``cmake --install``
puts the package in ``share/qprio/pytest/``). Python standard library only.

    PYTHONPATH=/usr/local/share/qprio/pytest pytest -p qprio_pytest

Configuration (options win over the environment):
  --qprio-server URL     QPRIO_SERVER     qpriod, e.g. http://qprio.internal:8080 (host:port means http)
  --qprio-project NAME   QPRIO_PROJECT
  --qprio-cycle ID       QPRIO_CYCLE      this CI run's id; without it nothing is recorded
  (token)                QPRIO_TOKEN      sent as "Authorization: Bearer"
  --qprio-time-budget D  QPRIO_TIME_BUDGET  90s, 10m, 1h30m, 500ms or bare seconds (0 allowed): the sum of
                                          the selected tests' expected durations; or a share of the whole
                                          suite's expected time (20%). qpriod selects (at least one test);
                                          the rest is deselected
  --qprio-confidence C   QPRIO_CONFIDENCE  90% or 0.9: run the smallest share of the expected time that ran
                                          a failing test in that share of the project's last failing cycles
  --qprio-full-every N   QPRIO_FULL_EVERY  every Nth cycle of the project runs everything (0: never)
  (full run)             QPRIO_FULL=1     run everything now; so does "[qprio full]" in the commit message
  --qprio-group module|none               module: keep each module's tests together (module fixtures are
                                          set up once), modules ordered by their best-ranked test
  --qprio-timeout S      (default 5)      seconds per request to qpriod
  --qprio-changed-since REV  QPRIO_CHANGED_SINCE  send the files of `git diff --name-only REV...HEAD` as the
                                          change; default on a GitHub Actions pull request
                                          origin/$GITHUB_BASE_REF, on a GitLab merge request
                                          $CI_MERGE_REQUEST_DIFF_BASE_SHA, else none
  --qprio-strict                          fail when qpriod cannot be used instead of warning

qpriod decides the selection and answers the selected tests first: order[:selected] runs. One line
after pytest's "collected N items" says what the subset rests on, e.g. "qprio: confidence 90% over 50
failing cycles -> 23% of the expected time, 41 of 400 tests". The tests' run order is posted with the
results ("executed_order"), so qpriod scores the order that ran (with --qprio-group module too).

Without a server and a project the plugin does nothing. It never changes what pytest collects nor its
exit status: when qpriod is down, slow or answers an error, the tests run in pytest's own order and
one warning line is printed (with --qprio-strict the run fails instead); when it did not answer at
all, the results are not posted either, and that same line says so.

Recorded per test (node id exactly as pytest prints it): passed; failed (the test body failed, or a
strict xpass); error (setup or teardown failed, or the module failed to import: id = the file's node
id); skipped (skip marks, pytest.skip, and xfail, which is an expected failure and carries no signal);
a non-strict xpass is passed. The duration is the call phase's. Each rerun of pytest-rerunfailures is
posted as one more run of the same test, which qpriod merges (failed if any run failed, durations add,
flaky when the runs disagree). Each result carries its module's path relative to the git checkout's top
level (else to pytest's rootdir) as "file", which qpriod matches against a change's files.

The change list is an optimisation: when git fails (no checkout, a shallow clone without REV, git
missing) one warning line is printed and the tests are ordered without it, also with --qprio-strict.

The package: ``selection`` (the subset syntax and the line saying what qpriod selected), ``git`` (the
change, the commit message, the checkout's top level), ``api`` (the requests), ``options`` (the options
and their environment variables), ``plugin`` (the hooks of one session); this module holds the hooks
pytest calls on the module it loads with ``-p``.
"""

import pytest

from .api import QprioError
from .git import default_changed_since, fit_changed_files, git_changed_files, git_commit_message, git_top_level
from .git import repository_path
from .options import add_options, option
from .plugin import QprioPlugin
from .selection import describe_selection, full_run_reason, parse_duration, parse_full_every, parse_share
from .selection import parse_time_budget

__all__ = ["QprioError", "QprioPlugin", "default_changed_since", "describe_selection", "fit_changed_files",
           "full_run_reason", "git_changed_files", "git_commit_message", "git_top_level", "parse_duration",
           "parse_full_every", "parse_share", "parse_time_budget", "repository_path"]


def pytest_addoption(parser):
    add_options(parser)


def pytest_configure(config):
    if hasattr(config, "workerinput"):
        return  # pytest-xdist worker: the controller records; ordering across workers is xdist's
    server = option(config, "--qprio-server", "QPRIO_SERVER")
    project = option(config, "--qprio-project", "QPRIO_PROJECT")
    if not server or not project:
        if config.getoption("--qprio-strict"):
            raise pytest.UsageError("qprio: no server or project (--qprio-server/QPRIO_SERVER, "
                                    "--qprio-project/QPRIO_PROJECT) (--qprio-strict)")
        return
    config.pluginmanager.register(QprioPlugin(config), "qprio-plugin")
