"""The plugin's command-line options, each read with its environment variable as the fallback, and the
request's subset fields they give (a bad value is a pytest usage error naming the option)."""

import os

import pytest

from .selection import parse_full_every, parse_share, parse_time_budget


def add_options(parser):
    group = parser.getgroup("qprio", "qprio test prioritization")
    group.addoption("--qprio-server", default=None, help="qpriod URL (default: $QPRIO_SERVER)")
    group.addoption("--qprio-project", default=None, help="qprio project (default: $QPRIO_PROJECT)")
    group.addoption("--qprio-cycle", default=None, help="this CI run's id (default: $QPRIO_CYCLE)")
    group.addoption("--qprio-time-budget", default=None,
                    help="run only what qpriod selects for this much expected test time (90s, 10m, 500ms, 45) or "
                         "this share of the suite's expected time (20%%)")
    group.addoption("--qprio-confidence", default=None,
                    help="run the smallest share of the expected time that caught a failure in this share of the "
                         "project's recent failing cycles: 90%% or 0.9 (default: $QPRIO_CONFIDENCE)")
    group.addoption("--qprio-full-every", default=None,
                    help="every Nth cycle of the project runs everything, 0: never (default: $QPRIO_FULL_EVERY)")
    group.addoption("--qprio-group", default="none", choices=("none", "module"),
                    help="module: keep each module's tests together, modules by their best-ranked test")
    group.addoption("--qprio-timeout", default=5.0, type=float, help="seconds per request to qpriod (default 5)")
    group.addoption("--qprio-changed-since", default=None,
                    help="send `git diff --name-only REV...HEAD` as the change (default: $QPRIO_CHANGED_SINCE, "
                         "else the pull or merge request's base on GitHub Actions and GitLab CI)")
    group.addoption("--qprio-strict", action="store_true", default=False,
                    help="fail the run when qpriod cannot be used instead of warning (not for git problems)")


def option(config, name, env):
    """The option's value, else the environment variable's ('' when neither is set)."""
    value = config.getoption(name)
    if value is None or value == "":
        value = os.environ.get(env, "")
    return value


def subset_fields(config):
    """The request's subset fields from the options (else the environment); a bad value is a usage error
    naming the option."""
    fields = {}
    budget = option(config, "--qprio-time-budget", "QPRIO_TIME_BUDGET")
    confidence = option(config, "--qprio-confidence", "QPRIO_CONFIDENCE")
    every = option(config, "--qprio-full-every", "QPRIO_FULL_EVERY")
    if budget and confidence:
        raise pytest.UsageError("--qprio-time-budget (QPRIO_TIME_BUDGET) and --qprio-confidence (QPRIO_CONFIDENCE) "
                                "cannot both be given: a subset is one or the other")
    if budget:
        parsed = parse_time_budget(budget)
        if parsed is None:
            raise pytest.UsageError("--qprio-time-budget (QPRIO_TIME_BUDGET) must be a duration (90s, 10m, 1h30m, "
                                    "500ms, a number of seconds, 0) or a share (20%%), not %r" % budget)
        fields.update(parsed)
    if confidence:
        share = parse_share(confidence)
        if share is None:
            raise pytest.UsageError("--qprio-confidence (QPRIO_CONFIDENCE) must be a share in (0, 100%%]: 90%% or "
                                    "0.9, not %r" % confidence)
        fields["confidence"] = share
    if every:
        n = parse_full_every(every)
        if n is None:
            raise pytest.UsageError("--qprio-full-every (QPRIO_FULL_EVERY) must be an integer 0..100000, not %r" % every)
        fields["full_every"] = n
    return fields
