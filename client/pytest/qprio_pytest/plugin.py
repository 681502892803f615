"""QprioPlugin, registered for one pytest session: orders (and with a subset deselects) the collected
tests by qpriod's answer, turns pytest's reports into one result per run of each test, and posts them
with the order they ran in when the session ends. It never changes what pytest collects nor its exit
status (but for --qprio-strict)."""

import os

import pytest

from .api import Api, QprioError, project_path
from .git import default_changed_since, fit_changed_files, git_changed_files, git_commit_message
from .git import git_top_level, repository_path
from .options import option, subset_fields
from .selection import answered_selection, asks_subset, describe_selection, full_run_reason


class QprioPlugin:
    def __init__(self, config):
        self.config = config
        self.server = option(config, "--qprio-server", "QPRIO_SERVER")
        self.project = option(config, "--qprio-project", "QPRIO_PROJECT")
        self.cycle = option(config, "--qprio-cycle", "QPRIO_CYCLE")
        self.token = os.environ.get("QPRIO_TOKEN", "")
        self.group = config.getoption("--qprio-group")
        self.strict = config.getoption("--qprio-strict")
        timeout = config.getoption("--qprio-timeout")
        if not timeout > 0:
            raise pytest.UsageError("--qprio-timeout must be a positive number of seconds")
        self.asked = subset_fields(config)  # the request's subset fields (time_budget, confidence, ...)
        self.api = Api(self.server, self.token, timeout)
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

    def say_at_end(self, line):
        if self.config.pluginmanager.get_plugin("terminalreporter") is None:
            self.say(line)
        else:
            self.final_lines.append(line)

    def pytest_terminal_summary(self, terminalreporter):
        for line in self.final_lines:
            terminalreporter.write_line(line)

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
        body = self.prioritize_body(ids)
        answer = self.checked_answer(body, ids)
        if answer is not None:
            self.apply_answer(config, items, body, answer)

    def prioritize_body(self, ids):
        """The prioritize request: the tests, the cycle, the subset, a full run's reason and the change."""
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
        return body

    def checked_answer(self, body, ids):
        """qpriod's checked answer, or None when there is none to use (one warning: pytest's order runs)."""
        try:
            _, answer = self.api.call("POST", project_path(self.project, "prioritize"), body)
            order = answer.get("order") if isinstance(answer, dict) else None
            if not isinstance(order, list) or sorted(order) != sorted(ids):
                raise QprioError("qpriod's answer is not an order of the collected tests")
        except QprioError as e:
            consequence = "running in pytest's own order" + (", without the subset" if asks_subset(self.asked) else "")
            if e.unreachable:
                self.unreachable = True
                if self.cycle:
                    consequence += "; results will not be recorded"
            self.problem(str(e), consequence)
            return None
        return answer

    def apply_answer(self, config, items, body, answer):
        """Reorders `items` to the answer's order[:selected], deselects the rest, says what was chosen."""
        order = answer["order"]
        selected = answered_selection(answer, len(order))
        if selected is None:
            if asks_subset(self.asked):
                self.say("qprio: warning: qpriod's answer has no \"selected\" (a qpriod older than this subset?); "
                         "running every test")
            selected = len(order)
        by_id = {item.nodeid: item for item in items}
        chosen, dropped = order[:selected], order[selected:]
        if self.group == "module":
            chosen = group_by_module(chosen)
        items[:] = [by_id[i] for i in chosen]
        if dropped:
            config.hook.pytest_deselected(items=[by_id[i] for i in dropped])
        known = len(order) - int(answer.get("unknown_tests", 0) or 0)
        line = "qprio: %d tests ordered by project %s (model version %s, %d known)" % (
            len(order), self.project, answer.get("model_version"), known)
        if dropped:
            line += "; %d selected, %d deselected" % (len(chosen), len(dropped))
        self.say(line)
        said = describe_selection(body, answer, selected, len(order))
        if said:
            self.say("qprio: " + said)
        if known == 0 and (answer.get("model_version") or 0) > 0:
            self.say("qprio: warning: none of the %d tests is known to project %s although it has history; "
                     "were earlier cycles recorded with other test ids?" % (len(order), self.project))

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
                "POST", project_path(self.project, "cycles"),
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


def group_by_module(order):
    """Each module's tests together in rank order; modules in the order of their best-ranked test."""
    modules = {}
    for nodeid in order:
        modules.setdefault(nodeid.split("::", 1)[0], []).append(nodeid)
    return [nodeid for tests in modules.values() for nodeid in tests]
