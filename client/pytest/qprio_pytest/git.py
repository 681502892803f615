"""git, run without a shell: the change under test (`git diff --name-only REV...HEAD`, fitted to
qpriod's bounds), the commit message (for "[qprio full]"), and the checkout's top level that each
result's file is relative to. Every git failure is an answer (None), never an exception: the change
is an optimisation."""

import os
import subprocess


def _git_timeout(timeout):
    # A merge base in a large repository on a cold disk takes seconds: never less than 10.
    return max(10.0, timeout)


def default_changed_since(environ):
    """The base a CI names for the change under test: a GitHub Actions pull request's base branch (as
    actions/checkout fetches it, origin/<base>), a GitLab merge request's diff base; else ''."""
    if environ.get("GITHUB_BASE_REF"):
        return "origin/" + environ["GITHUB_BASE_REF"]
    return environ.get("CI_MERGE_REQUEST_DIFF_BASE_SHA", "")


def git_commit_message(cwd, timeout):
    """`git log -1 --format=%B` in cwd, or None when git fails (then there is no full run, no warning)."""
    try:
        run = subprocess.run(["git", "log", "-1", "--format=%B"], cwd=cwd, stdin=subprocess.DEVNULL,
                             capture_output=True, timeout=_git_timeout(timeout))
    except (OSError, subprocess.SubprocessError):
        return None
    return run.stdout.decode("utf-8", "replace") if run.returncode == 0 else None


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
