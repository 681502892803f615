"""The subset a run asks qpriod for, in the text CI users write (the same syntax as `qprio prioritize`
and the Jest sequencer), and the line saying what qpriod selected. qpriod decides the selection;
nothing here fills a budget."""

import re

_DURATION = re.compile(r"(\d+(?:\.\d*)?|\.\d+)(ms|h|m|s)?")
_UNIT = {"h": 3600.0, "m": 60.0, "s": 1.0, "ms": 0.001, None: 1.0}
_RANK = {"h": 4, "m": 3, "s": 2, "ms": 1, None: 0}

SUBSET_FIELDS = ("time_budget", "time_share", "confidence")  # the request fields that ask for a subset


def asks_subset(fields):
    """Whether the request fields ask qpriod for a subset (a full run or full_every alone does not)."""
    return any(k in fields for k in SUBSET_FIELDS)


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


def _percent(share):
    return "%.3g%%" % (share * 100.0)


def describe_selection(asked, answer, selected, total, unit="tests"):
    """One line (without "qprio: ") saying what the answer's subset / full run rests on; "" when there is
    nothing to say (no subset asked for, no full run). The same text as `qprio prioritize` prints."""
    count = "%d of %d %s" % (selected, total, unit)
    if answer.get("full_run") is True:
        why = answer.get("full_run_reason")
        return "full run: %s (%d %s)" % (why if isinstance(why, str) else "everything selected", total, unit)
    if not asks_subset(asked):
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


def answered_selection(answer, order_size):
    """How many tests of the order run: the answer's "selected", clamped (never none of a non-empty
    order, whatever an answer says), or None when the answer has none."""
    selected = answer.get("selected")
    if isinstance(selected, int) and not isinstance(selected, bool) and selected >= 0:
        return max(1, min(selected, order_size))
    return None
