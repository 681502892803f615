"""qprio_pytest: run pytest's tests in the order qpriod answers and record the results.

Load it with ``-p qprio_pytest`` and this file's directory on PYTHONPATH (``cmake --install`` puts it
in ``share/qprio/pytest/``). Python standard library only.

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
"""

import json
import os
import re
import subprocess
import urllib.error
import urllib.parse
import urllib.request

import pytest

def pytest_addoption(parser):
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


_DURATION = re.compile(r"(\d+(?:\.\d*)?|\.\d+)(ms|h|m|s)?")
_UNIT = {"h": 3600.0, "m": 60.0, "s": 1.0, "ms": 0.001, None: 1.0}
_RANK = {"h": 4, "m": 3, "s": 2, "ms": 1, None: 0}


def parse_duration(text):
    """Seconds for 90s, 10m, 1h30m, 1.5h, 500ms or a bare number (0 allowed); None when malformed."""
    text = text.strip()
    if not text:
        return None
    pos, total, last = 0, 0.0, 5
    while pos < len(text):
        m = _DURATION.match(text, pos)
        if not m:
            return None
        unit = m.group(2)
        rank = _RANK[unit]
        if rank >= last or (unit is None and last != 5):
            return None  # units largest first; a bare number only alone
        last = rank
        total += float(m.group(1)) * _UNIT[unit]
        pos = m.end()
    return total


def parse_share(text, allow_fraction=True):
    """A share in (0, 1] for "20%" (or, allow_fraction, "0.2"); None when malformed or out of range."""
    text = text.strip()
    try:
        if text.endswith("%"):
            value = float(text[:-1]) / 100.0 if re.fullmatch(r"\d+(\.\d*)?|\.\d+", text[:-1]) else None
        else:
            value = float(text) if allow_fraction and re.fullmatch(r"\d+(\.\d*)?|\.\d+", text) else None
    except ValueError:
        return None
    return value if value is not None and 0.0 < value <= 1.0 else None


def parse_time_budget(text):
    """{"time_budget": seconds} for a duration, {"time_share": share} for "20%"; None when malformed."""
    if text.strip().endswith("%"):
        share = parse_share(text, allow_fraction=False)
        return None if share is None else {"time_share": share}
    seconds = parse_duration(text)
    return None if seconds is None else {"time_budget": seconds}


def parse_full_every(text):
    """An integer 0..100000 (qpriod's bound), else None."""
    text = text.strip()
    return int(text) if re.fullmatch(r"\d{1,6}", text) and int(text) <= 100000 else None


def full_run_reason(qprio_full, commit_message):
    """Why this run must run everything (QPRIO_FULL=1, or "[qprio full]" in the commit message), or None."""
    if qprio_full in ("1", "true", "yes"):
        return "QPRIO_FULL=" + qprio_full
    if commit_message and "[qprio full]" in commit_message:
        return "the commit message says [qprio full]"
    return None


def git_commit_message(cwd, timeout):
    """`git log -1 --format=%B` in cwd, or None when git fails (then there is no full run, no warning)."""
    try:
        run = subprocess.run(["git", "log", "-1", "--format=%B"], cwd=cwd, stdin=subprocess.DEVNULL,
                             capture_output=True, timeout=_git_timeout(timeout))
    except (OSError, subprocess.SubprocessError):
        return None
    return run.stdout.decode("utf-8", "replace") if run.returncode == 0 else None


def _percent(share):
    return "%.3g%%" % (share * 100.0)


def describe_selection(asked, answer, selected, total, unit="tests"):
    """One line (without "qprio: ") saying what the answer's subset / full run rests on; "" when there is
    nothing to say (no subset asked for, no full run). The same text as `qprio prioritize` prints."""
    count = "%d of %d %s" % (selected, total, unit)
    if answer.get("full_run") is True:
        why = answer.get("full_run_reason")
        return "full run: %s (%d %s)" % (why if isinstance(why, str) else "everything selected", total, unit)
    if not any(k in asked for k in ("time_budget", "time_share", "confidence")):
        return ""
    subset = answer.get("subset") if isinstance(answer.get("subset"), dict) else {}
    number = lambda key: subset.get(key) if isinstance(subset.get(key), (int, float)) else asked.get(key)
    if number("confidence") is not None:
        line = "confidence " + _percent(number("confidence"))
        if isinstance(subset.get("cycles"), int):
            line += " over %d failing cycles" % subset["cycles"]
    elif number("time_share") is not None:
        line = "time share " + _percent(number("time_share"))
    else:
        line = "time budget %g s" % number("time_budget")
    if isinstance(subset.get("reason"), str):
        return "%s: everything selected: %s (%s)" % (line, subset["reason"], count)
    if isinstance(subset.get("share"), (int, float)):
        line += " -> %s of the expected time, %s" % (_percent(subset["share"]), count)
    else:
        line += " -> " + count
    if subset.get("forced_first") is True:
        line += " (nothing fitted: the first one is taken so the run is not empty)"
    return line


def default_changed_since(environ):
    """The base a CI names for the change under test: a GitHub Actions pull request's base branch (as
    actions/checkout fetches it, origin/<base>), a GitLab merge request's diff base; else ''."""
    if environ.get("GITHUB_BASE_REF"):
        return "origin/" + environ["GITHUB_BASE_REF"]
    return environ.get("CI_MERGE_REQUEST_DIFF_BASE_SHA", "")


def _git_timeout(timeout):
    # A merge base in a large repository on a cold disk takes seconds: never less than 10.
    return max(10.0, timeout)


def git_changed_files(rev, cwd, timeout):
    """(files, None) for `git diff --name-only REV...HEAD` in cwd, repository-relative; (None, why) when
    git fails. No shell: the revision reaches git as one argument."""
    command = "git diff --name-only %s...HEAD" % rev
    if not rev or rev.startswith("-"):
        return None, "--qprio-changed-since %r is not a revision" % rev
    try:
        # -z: raw NUL-separated paths (no quoting of unusual names); diff.relative=false: paths from the
        # top level whatever the user's config says.
        run = subprocess.run(["git", "-c", "diff.relative=false", "diff", "--name-only", "-z", "--no-color",
                              rev + "...HEAD", "--"], cwd=cwd, stdin=subprocess.DEVNULL, capture_output=True,
                             timeout=_git_timeout(timeout))
    except FileNotFoundError:
        return None, "%s: cannot run git: not found" % command
    except subprocess.TimeoutExpired:
        return None, "%s: git did not finish within %g s" % (command, _git_timeout(timeout))
    except OSError as e:
        return None, "%s: cannot run git: %s" % (command, e)
    if run.returncode != 0:
        said = run.stderr.decode("utf-8", "replace").strip().splitlines()
        why = "%s: git exited with status %d%s" % (command, run.returncode, (": " + said[0]) if said else "")
        if _is_shallow(cwd, timeout):
            why += " (a shallow clone: fetch %s and the history down to the merge base, see docs/CI.md)" % rev
        return None, why
    return [f for f in run.stdout.decode("utf-8", "surrogateescape").split("\0") if f], None


MAX_CHANGED_FILES = 100000  # qpriod's bounds for changed_files: beyond them it refuses the whole request
MAX_CHANGED_FILE_BYTES = 4096


def fit_changed_files(files):
    """(files, why): repeats merged, paths that are not UTF-8 or longer than qpriod takes left out, and
    a list still over its limit left out entirely (a change that large says nothing about one test)."""
    kept, seen, dropped = [], set(), 0
    for f in files:
        try:
            size = len(f.encode("utf-8"))
        except UnicodeEncodeError:  # bytes git printed that are not UTF-8 (kept as surrogates)
            size = None
        if size is None or size > MAX_CHANGED_FILE_BYTES:
            dropped += 1
        elif f not in seen:
            seen.add(f)
            kept.append(f)
    why = []
    if dropped:
        why.append("%d changed paths that are not UTF-8 or longer than %d bytes left out" % (dropped, MAX_CHANGED_FILE_BYTES))
    if len(kept) > MAX_CHANGED_FILES:
        why.append("%d changed files are more than qpriod reads (%d), so none are sent" % (len(kept), MAX_CHANGED_FILES))
        kept = None
    return kept, "; ".join(why)


def _is_shallow(cwd, timeout):
    try:
        run = subprocess.run(["git", "rev-parse", "--is-shallow-repository"], cwd=cwd, stdin=subprocess.DEVNULL,
                             capture_output=True, timeout=_git_timeout(timeout))
    except (OSError, subprocess.SubprocessError):
        return False
    return run.returncode == 0 and run.stdout.startswith(b"true")


def git_top_level(cwd, timeout):
    """The checkout's top level (a real path), or None outside one."""
    try:
        run = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=cwd, stdin=subprocess.DEVNULL,
                             capture_output=True, timeout=_git_timeout(timeout))
    except (OSError, subprocess.SubprocessError):
        return None
    top = run.stdout.decode("utf-8", "surrogateescape").strip()
    return os.path.realpath(top) if run.returncode == 0 and top else None


def repository_path(path, top, rootdir):
    """`path` (absolute) relative to the checkout's top level, else to rootdir; '/' separators; None
    when it lies outside both."""
    real = os.path.realpath(path)
    for base in (top, os.path.realpath(rootdir)):
        if base:
            rel = os.path.relpath(real, base)
            if rel != "." and not rel.startswith(".." + os.sep) and rel != "..":
                return rel.replace(os.sep, "/")
    return None


class QprioError(Exception):
    def __init__(self, message, unreachable=False, status=0):
        super().__init__(message)
        self.unreachable = unreachable  # no answer at all (refused, timeout): do not try again
        self.status = status  # the HTTP status of an error answer, else 0


class _Api:
    def __init__(self, server, token, timeout):
        if "://" not in server:
            server = "http://" + server
        self.base = server.rstrip("/")
        self.token = token
        self.timeout = timeout

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode("utf-8")
        request = urllib.request.Request(self.base + path, data=data, method=method)
        request.add_header("Accept", "application/json")
        if data is not None:
            request.add_header("Content-Type", "application/json")
        if self.token:
            request.add_header("Authorization", "Bearer " + self.token)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return response.status, json.loads(response.read().decode("utf-8"))
        except urllib.error.HTTPError as e:
            message = ""
            try:
                error = json.loads(e.read().decode("utf-8")).get("error", {})
                message = "%s: %s" % (error.get("code", ""), error.get("message", ""))
            except Exception:
                pass
            raise QprioError("qpriod at %s answered %d %s" % (self.base, e.code, message), status=e.code) from None
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise QprioError("cannot reach qpriod at %s: %s" % (self.base, reason), unreachable=True) from None
        except ValueError:
            raise QprioError("qpriod at %s answered something that is not JSON" % self.base) from None


def _option(config, name, env):
    value = config.getoption(name)
    if value is None or value == "":
        value = os.environ.get(env, "")
    return value


def _subset_fields(config):
    """The request's subset fields from the options (else the environment); a bad value is a usage error
    naming the option."""
    fields = {}
    budget = _option(config, "--qprio-time-budget", "QPRIO_TIME_BUDGET")
    confidence = _option(config, "--qprio-confidence", "QPRIO_CONFIDENCE")
    every = _option(config, "--qprio-full-every", "QPRIO_FULL_EVERY")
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


class QprioPlugin:
    def __init__(self, config):
        self.config = config
        self.server = _option(config, "--qprio-server", "QPRIO_SERVER")
        self.project = _option(config, "--qprio-project", "QPRIO_PROJECT")
        self.cycle = _option(config, "--qprio-cycle", "QPRIO_CYCLE")
        self.token = os.environ.get("QPRIO_TOKEN", "")
        self.group = config.getoption("--qprio-group")
        self.strict = config.getoption("--qprio-strict")
        timeout = config.getoption("--qprio-timeout")
        if not timeout > 0:
            raise pytest.UsageError("--qprio-timeout must be a positive number of seconds")
        self.asked = _subset_fields(config)  # the request's subset fields (time_budget, confidence, ...)
        self.api = _Api(self.server, self.token, timeout)
        self.timeout = timeout
        self.changed_since = (config.getoption("--qprio-changed-since") or os.environ.get("QPRIO_CHANGED_SINCE")
                              or default_changed_since(os.environ))
        self.files = {}       # node id -> its module's repository-relative path
        self._top = False     # the checkout's top level once asked (None outside one)
        self.results = []     # finished runs: {"test", "verdict", "duration"}
        self.attempts = {}    # node id -> the run in progress
        self.final_lines = []  # printed in the terminal summary, after pytest's progress line
        self.collect_lines = []  # printed after pytest's "collected N items", on lines of their own
        self.collecting = True
        self.executed = []    # node ids in the order they started (pytest_runtest_logstart)
        self.unreachable = False  # qpriod did not answer the prioritize request: one warning is enough

    # -- output ------------------------------------------------------------------------------------
    def say(self, line):
        reporter = self.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is None:  # -p no:terminal
            os.write(2, (line + "\n").encode("utf-8", "replace"))
        elif self.collecting:
            # pytest's "collecting ..." has no newline yet (under -v too): these lines follow its
            # "collected N items" instead (pytest_report_collectionfinish).
            self.collect_lines.append(line)
        else:
            reporter.write_line(line)

    def pytest_report_collectionfinish(self, config, items):
        self.collecting = False
        lines, self.collect_lines = self.collect_lines, []
        return lines

    def problem(self, message, consequence):
        if self.strict:
            raise pytest.UsageError("qprio: " + message + " (--qprio-strict)")
        self.say("qprio: warning: %s; %s" % (message, consequence))

    # -- files -------------------------------------------------------------------------------------
    def top_level(self):
        if self._top is False:
            self._top = git_top_level(str(self.config.rootpath), self.timeout)
        return self._top

    def source_file(self, path):
        return repository_path(str(path), self.top_level(), str(self.config.rootpath))

    def changed_files(self):
        """The change as a list, or None (no base, or git failed: one warning, never a failure)."""
        if not self.changed_since:
            return None
        files, why = git_changed_files(self.changed_since, str(self.config.rootpath), self.timeout)
        if why:
            self.say("qprio: warning: %s; ordering without changed files" % why)
            return None
        files, why = fit_changed_files(files)
        if why:
            self.say("qprio: warning: %s" % why)
        return files

    # -- ordering ----------------------------------------------------------------------------------
    @pytest.hookimpl(trylast=True)
    def pytest_collection_modifyitems(self, session, config, items):
        if not items:
            return
        ids = [item.nodeid for item in items]
        for item in items:
            path = getattr(item, "path", None) or getattr(item, "fspath", None)
            file = self.source_file(path) if path is not None else None
            self.files[item.nodeid] = file or item.location[0].replace(os.sep, "/")
        if len(set(ids)) != len(ids):
            self.problem("pytest collected the same node id twice", "running in pytest's own order")
            return
        body = {"tests": ids}
        if self.cycle:
            body["cycle"] = self.cycle
        body.update(self.asked)
        if "full" not in body:
            reason = (full_run_reason(os.environ.get("QPRIO_FULL", ""), None) or
                      full_run_reason("", git_commit_message(str(self.config.rootpath), self.timeout)))
            if reason:
                body["full"], body["full_reason"] = True, reason
        changed = self.changed_files()
        if changed is not None:
            body["changed_files"] = changed
        subset = any(k in self.asked for k in ("time_budget", "time_share", "confidence"))
        try:
            _, answer = self.api.call("POST", "/api/v1/projects/%s/prioritize" % urllib.parse.quote(self.project, safe=""),
                                      body)
            order = answer.get("order") if isinstance(answer, dict) else None
            if not isinstance(order, list) or sorted(order) != sorted(ids):
                raise QprioError("qpriod's answer is not an order of the collected tests")
        except QprioError as e:
            consequence = "running in pytest's own order" + (", without the subset" if subset else "")
            if e.unreachable:
                self.unreachable = True
                if self.cycle:
                    consequence += "; results will not be recorded"
            self.problem(str(e), consequence)
            return
        # qpriod selects: order[:selected] runs (never none of a non-empty order).
        selected = answer.get("selected")
        if isinstance(selected, int) and not isinstance(selected, bool) and selected >= 0:
            selected = max(1, min(selected, len(order)))
        else:
            if subset:
                self.say("qprio: warning: qpriod's answer has no \"selected\" (a qpriod older than this subset?); "
                         "running every test")
            selected = len(order)
        by_id = {item.nodeid: item for item in items}
        chosen, dropped = order[:selected], order[selected:]
        if self.group == "module":
            chosen = _group_by_module(chosen)
        items[:] = [by_id[i] for i in chosen]
        if dropped:
            config.hook.pytest_deselected(items=[by_id[i] for i in dropped])
        known = len(ids) - int(answer.get("unknown_tests", 0) or 0)
        line = "qprio: %d tests ordered by project %s (model version %s, %d known)" % (
            len(ids), self.project, answer.get("model_version"), known)
        if dropped:
            line += "; %d selected, %d deselected" % (len(chosen), len(dropped))
        self.say(line)
        said = describe_selection(body, answer, selected, len(order))
        if said:
            self.say("qprio: " + said)
        if known == 0 and (answer.get("model_version") or 0) > 0:
            self.say("qprio: warning: none of the %d tests is known to project %s although it has history; "
                     "were earlier cycles recorded with other test ids?" % (len(ids), self.project))

    # -- results -----------------------------------------------------------------------------------
    def _finish(self, nodeid):
        run = self.attempts.pop(nodeid, None)
        if run is not None and run["verdict"] is not None:
            result = {"test": nodeid, "verdict": run["verdict"], "duration": run["duration"]}
            if self.files.get(nodeid):
                result["file"] = self.files[nodeid]
            self.results.append(result)

    def pytest_runtest_logstart(self, nodeid, location):
        self.executed.append(nodeid)  # the order the tests ran in (reruns start again: kept once)

    def pytest_collectreport(self, report):
        if report.failed and report.nodeid:
            # An import error: pytest fails the run; the file is recorded as an error so it goes first next time.
            result = {"test": report.nodeid, "verdict": "error", "duration": 0.0}
            file = self.source_file(os.path.join(str(self.config.rootpath), report.nodeid.split("::", 1)[0]))
            if file:
                result["file"] = file
            self.results.append(result)

    def pytest_runtest_logreport(self, report):
        nodeid, when, outcome = report.nodeid, report.when, report.outcome
        if when == "setup":
            self._finish(nodeid)  # a rerun starts: the previous attempt is over
            self.attempts[nodeid] = {"verdict": None, "duration": 0.0}
        run = self.attempts.setdefault(nodeid, {"verdict": None, "duration": 0.0})
        if when == "call":
            run["duration"] = max(0.0, float(report.duration))
        if outcome == "rerun":  # pytest-rerunfailures: this attempt failed and will be run again
            run["verdict"] = "failed" if when == "call" else "error"
            self._finish(nodeid)
            return
        if when == "setup":
            if outcome == "failed":
                run["verdict"] = "error"
            elif outcome == "skipped":
                run["verdict"] = "skipped"
        elif when == "call":
            if outcome == "passed":
                run["verdict"] = "passed"
            elif outcome == "failed":
                run["verdict"] = "failed"
            else:
                run["verdict"] = "skipped"  # pytest.skip() or xfail
        elif when == "teardown":
            if outcome == "failed" and run["verdict"] not in ("failed", "error"):
                run["verdict"] = "error"
            self._finish(nodeid)

    def pytest_sessionfinish(self, session, exitstatus):
        for nodeid in list(self.attempts):
            self._finish(nodeid)
        if not self.cycle:
            if self.results:
                self.say_at_end("qprio: warning: no cycle id (--qprio-cycle or QPRIO_CYCLE); results not recorded")
            return
        if not self.results or self.unreachable:
            return
        try:
            status, answer = self.api.call(
                "POST", "/api/v1/projects/%s/cycles" % urllib.parse.quote(self.project, safe=""),
                {"cycle": self.cycle, "results": self.results, "executed_order": self.executed_order()})
        except QprioError as e:
            if self.strict:
                self.say_at_end("qprio: error: %s; results not recorded (--qprio-strict)" % e)
                if session.exitstatus == 0:
                    session.exitstatus = 1
                return
            self.say_at_end("qprio: warning: %s; results not recorded" % e)
            return
        self.say_at_end("qprio: recorded %s tests (%s failures) for cycle %s of project %s, model version %s%s" % (
            answer.get("tests"), answer.get("failures"), self.cycle, self.project, answer.get("model_version"),
            " (already recorded, unchanged)" if status == 200 else ""))

    def executed_order(self):
        """The recorded tests in the order they started, each once (collection errors are not run: qpriod
        places them after)."""
        recorded = {r["test"] for r in self.results}
        order, seen = [], set()
        for nodeid in self.executed:
            if nodeid in recorded and nodeid not in seen:
                seen.add(nodeid)
                order.append(nodeid)
        return order

    def say_at_end(self, line):
        if self.config.pluginmanager.get_plugin("terminalreporter") is None:
            self.say(line)
        else:
            self.final_lines.append(line)

    def pytest_terminal_summary(self, terminalreporter):
        for line in self.final_lines:
            terminalreporter.write_line(line)


def _group_by_module(order):
    """Each module's tests together in rank order; modules in the order of their best-ranked test."""
    modules = {}
    for nodeid in order:
        modules.setdefault(nodeid.split("::", 1)[0], []).append(nodeid)
    return [nodeid for tests in modules.values() for nodeid in tests]


def pytest_configure(config):
    if hasattr(config, "workerinput"):
        return  # pytest-xdist worker: the controller records; ordering across workers is xdist's
    server = _option(config, "--qprio-server", "QPRIO_SERVER")
    project = _option(config, "--qprio-project", "QPRIO_PROJECT")
    if not server or not project:
        if config.getoption("--qprio-strict"):
            raise pytest.UsageError("qprio: no server or project (--qprio-server/QPRIO_SERVER, "
                                    "--qprio-project/QPRIO_PROJECT) (--qprio-strict)")
        return
    config.pluginmanager.register(QprioPlugin(config), "qprio-plugin")
