'use strict';
// Shared by qprio-sequencer.js and qprio-reporter.js: configuration from the environment, one JSON
// request to qpriod (Node's http/https only), test ids (the file path relative to Jest's rootDir,
// with '/' separators), the subset syntax of `qprio prioritize` (--time-budget as a duration or a
// share, --confidence, --full-every, QPRIO_FULL) and the line that says what qpriod selected, and git
// (the change since a base revision, the commit message, the checkout's top level) run without a shell.
const childProcess = require('child_process');
const http = require('http');
const https = require('https');
const fs = require('fs');
const path = require('path');

function config() {
  const env = process.env;
  return {
    server: env.QPRIO_SERVER || '',
    project: env.QPRIO_PROJECT || '',
    cycle: env.QPRIO_CYCLE || '',
    token: env.QPRIO_TOKEN || '',
    budget: env.QPRIO_TIME_BUDGET || '',
    confidence: env.QPRIO_CONFIDENCE || '',
    fullEvery: env.QPRIO_FULL_EVERY || '',
    full: env.QPRIO_FULL || '',
    timeout: Number(env.QPRIO_TIMEOUT || 5),
    strict: env.QPRIO_STRICT === '1' || env.QPRIO_STRICT === 'true',
    changedSince: env.QPRIO_CHANGED_SINCE || defaultChangedSince(env),
  };
}

// The base a CI names for the change under test: a GitHub Actions pull request's base branch (as
// actions/checkout fetches it, origin/<base>), a GitLab merge request's diff base; else ''.
function defaultChangedSince(env) {
  if (env.GITHUB_BASE_REF) return 'origin/' + env.GITHUB_BASE_REF;
  return env.CI_MERGE_REQUEST_DIFF_BASE_SHA || '';
}

// A merge base in a large repository on a cold disk takes seconds: never less than 10 s.
function gitTimeoutMs(cfg) {
  return Math.max(10, cfg.timeout > 0 ? cfg.timeout : 5) * 1000;
}

function runGit(args, cwd, cfg) {
  return childProcess.spawnSync('git', args, {cwd, timeout: gitTimeoutMs(cfg), maxBuffer: 64 * 1024 * 1024,
                                              stdio: ['ignore', 'pipe', 'pipe']});
}

// {files} for `git diff --name-only REV...HEAD` in cwd (repository-relative paths), or {problem} (one
// line) when git fails: no checkout, a shallow clone without REV, git missing.
function gitChangedFiles(rev, cwd, cfg) {
  const command = `git diff --name-only ${rev}...HEAD`;
  if (!rev || rev.startsWith('-')) return {problem: `QPRIO_CHANGED_SINCE '${rev}' is not a revision`};
  // -z: raw NUL-separated paths (no quoting of unusual names); diff.relative=false: paths from the top
  // level whatever the user's config says.
  const run = runGit(['-c', 'diff.relative=false', 'diff', '--name-only', '-z', '--no-color', `${rev}...HEAD`, '--'],
                     cwd, cfg);
  if (run.error) {
    const why = run.error.code === 'ETIMEDOUT' ? `git did not finish within ${gitTimeoutMs(cfg) / 1000} s`
                                               : `cannot run git: ${run.error.code || run.error.message}`;
    return {problem: `${command}: ${why}`};
  }
  if (run.status !== 0) {
    const said = String(run.stderr || '').trim().split('\n')[0];
    let problem = `${command}: git exited with status ${run.status}${said ? ': ' + said : ''}`;
    const shallow = runGit(['rev-parse', '--is-shallow-repository'], cwd, cfg);
    if (shallow.status === 0 && String(shallow.stdout).startsWith('true'))
      problem += ` (a shallow clone: fetch ${rev} and the history down to the merge base, see docs/CI.md)`;
    return {problem};
  }
  return {files: run.stdout.toString('utf8').split('\0').filter(f => f !== '')};
}

const MAX_CHANGED_FILES = 100000;  // qpriod's bounds for changed_files: beyond them it refuses the whole request
const MAX_CHANGED_FILE_BYTES = 4096;

// {files, why}: repeats merged, paths longer than qpriod takes left out, and a list still over its limit
// left out entirely (files null: a change that large says nothing about one test). Bytes git printed
// that are not UTF-8 arrive as U+FFFD, which qpriod takes.
function fitChangedFiles(files) {
  const fitting = files.filter(f => Buffer.byteLength(f, 'utf8') <= MAX_CHANGED_FILE_BYTES);
  const kept = [...new Set(fitting)];
  const why = [];
  const dropped = files.length - fitting.length;
  if (dropped) why.push(`${dropped} changed paths longer than ${MAX_CHANGED_FILE_BYTES} bytes left out`);
  if (kept.length > MAX_CHANGED_FILES) {
    why.push(`${kept.length} changed files are more than qpriod reads (${MAX_CHANGED_FILES}), so none are sent`);
    return {files: null, why: why.join('; ')};
  }
  return {files: kept, why: why.join('; ')};
}

// The checkout's top level (a real path), or null outside one.
function gitTopLevel(cwd, cfg) {
  const run = runGit(['rev-parse', '--show-toplevel'], cwd, cfg);
  const top = run.status === 0 ? String(run.stdout).trim() : '';
  try {
    return top ? fs.realpathSync(top) : null;
  } catch (e) {
    return null;
  }
}

// The real path (git names the top level by it), or the path itself when it is gone.
function realOrSame(p) {
  if (!p) return p;
  try {
    return fs.realpathSync(p);
  } catch (e) {
    return p;
  }
}

// A test file's path relative to the checkout's top level (else to rootDir), '/' separators.
function repositoryPath(top, rootDir, file) {
  const real = realOrSame(file);
  for (const base of [top, realOrSame(rootDir)]) {
    if (!base) continue;
    const rel = path.relative(base, real);
    if (rel && rel !== '..' && !rel.startsWith('..' + path.sep) && !path.isAbsolute(rel))
      return rel.split(path.sep).join('/');
  }
  return null;
}

// Seconds for 90s, 10m, 1h30m, 1.5h, 500ms or a bare number (0 allowed); null when malformed.
function parseDuration(text) {
  const units = {h: [3600, 4], m: [60, 3], s: [1, 2], ms: [0.001, 1]};
  const s = String(text).trim();
  if (s === '') return null;
  const re = /(\d+(?:\.\d*)?|\.\d+)(ms|h|m|s)?/y;
  let pos = 0, total = 0, last = 5;
  while (pos < s.length) {
    re.lastIndex = pos;
    const m = re.exec(s);
    if (!m) return null;
    const [scale, rank] = m[2] ? units[m[2]] : [1, 0];
    if (rank >= last || (!m[2] && last !== 5)) return null;
    last = rank;
    total += Number(m[1]) * scale;
    pos = re.lastIndex;
  }
  return total;
}

// A share in (0, 1] for '20%' (or, allowFraction, '0.2'); null when malformed or out of range.
function parseShare(text, allowFraction = true) {
  const s = String(text).trim();
  const number = /^(\d+(\.\d*)?|\.\d+)$/;
  let value = null;
  if (s.endsWith('%')) value = number.test(s.slice(0, -1)) ? Number(s.slice(0, -1)) / 100 : null;
  else if (allowFraction) value = number.test(s) ? Number(s) : null;
  return value !== null && value > 0 && value <= 1 ? value : null;
}

// {time_budget: seconds} for a duration, {time_share: share} for '20%'; null when malformed.
function parseTimeBudget(text) {
  if (String(text).trim().endsWith('%')) {
    const share = parseShare(text, false);
    return share === null ? null : {time_share: share};
  }
  const seconds = parseDuration(text);
  return seconds === null ? null : {time_budget: seconds};
}

// An integer 0..100000 (qpriod's bound), else null.
function parseFullEvery(text) {
  const s = String(text).trim();
  return /^\d{1,6}$/.test(s) && Number(s) <= 100000 ? Number(s) : null;
}

// The request's subset fields from the environment; throws an Error naming the variable for a bad value.
function subsetFields(cfg) {
  const fields = {};
  if (cfg.budget && cfg.confidence)
    throw new Error('qprio: QPRIO_TIME_BUDGET and QPRIO_CONFIDENCE cannot both be set: a subset is one or the other');
  if (cfg.budget) {
    const parsed = parseTimeBudget(cfg.budget);
    if (parsed === null)
      throw new Error(`qprio: QPRIO_TIME_BUDGET must be a duration (90s, 10m, 1h30m, 500ms, a number of seconds, 0) or a share (20%), not '${cfg.budget}'`);
    Object.assign(fields, parsed);
  }
  if (cfg.confidence) {
    const share = parseShare(cfg.confidence);
    if (share === null) throw new Error(`qprio: QPRIO_CONFIDENCE must be a share in (0, 100%]: 90% or 0.9, not '${cfg.confidence}'`);
    fields.confidence = share;
  }
  if (cfg.fullEvery) {
    const n = parseFullEvery(cfg.fullEvery);
    if (n === null) throw new Error(`qprio: QPRIO_FULL_EVERY must be an integer 0..100000, not '${cfg.fullEvery}'`);
    fields.full_every = n;
  }
  return fields;
}

// Why this run must run everything (QPRIO_FULL=1, or '[qprio full]' in the commit message), or null.
function fullRunReason(qprioFull, commitMessage) {
  if (['1', 'true', 'yes'].includes(qprioFull)) return `QPRIO_FULL=${qprioFull}`;
  if (commitMessage && commitMessage.includes('[qprio full]')) return 'the commit message says [qprio full]';
  return null;
}

// `git log -1 --format=%B` in cwd, or null when git fails (then there is no full run, no warning).
function gitCommitMessage(cwd, cfg) {
  const run = runGit(['log', '-1', '--format=%B'], cwd, cfg);
  return !run.error && run.status === 0 ? String(run.stdout) : null;
}

const percent = share => `${Number((share * 100).toPrecision(3))}%`;

// One line (without 'qprio: ') saying what the answer's subset / full run rests on; '' when there is
// nothing to say. The same text as `qprio prioritize` prints.
function describeSelection(asked, answer, selected, total, unit = 'tests') {
  const count = `${selected} of ${total} ${unit}`;
  if (answer.full_run === true) {
    const why = typeof answer.full_run_reason === 'string' ? answer.full_run_reason : 'everything selected';
    return `full run: ${why} (${total} ${unit})`;
  }
  if (!['time_budget', 'time_share', 'confidence'].some(k => k in asked)) return '';
  const subset = answer.subset && typeof answer.subset === 'object' ? answer.subset : {};
  const number = key => (typeof subset[key] === 'number' ? subset[key] : asked[key]);
  let line;
  if (number('confidence') !== undefined) {
    line = `confidence ${percent(number('confidence'))}`;
    if (Number.isInteger(subset.cycles)) line += ` over ${subset.cycles} failing cycles`;
  } else if (number('time_share') !== undefined) {
    line = `time share ${percent(number('time_share'))}`;
  } else {
    line = `time budget ${Number(number('time_budget').toPrecision(6))} s`;
  }
  if (typeof subset.reason === 'string') return `${line}: everything selected: ${subset.reason} (${count})`;
  line += typeof subset.share === 'number' ? ` -> ${percent(subset.share)} of the expected time, ${count}` : ` -> ${count}`;
  if (subset.forced_first === true) line += ' (nothing fitted: the first one is taken so the run is not empty)';
  return line;
}

function testId(rootDir, file) {
  return path.relative(rootDir, file).split(path.sep).join('/');
}

// Resolves to {status, body}; rejects with an Error whose message is one line.
function request(cfg, method, apiPath, body) {
  return new Promise((resolve, reject) => {
    let base = cfg.server.includes('://') ? cfg.server : 'http://' + cfg.server;
    base = base.replace(/\/+$/, '');
    let url;
    try {
      url = new URL(base + apiPath);
    } catch (e) {
      reject(new Error(`bad qpriod URL ${cfg.server}`));
      return;
    }
    const data = body === undefined ? null : Buffer.from(JSON.stringify(body), 'utf8');
    const headers = {Accept: 'application/json'};
    if (data) {
      headers['Content-Type'] = 'application/json';
      headers['Content-Length'] = data.length;
    }
    if (cfg.token) headers.Authorization = 'Bearer ' + cfg.token;
    const lib = url.protocol === 'https:' ? https : http;
    const timeoutMs = (cfg.timeout > 0 ? cfg.timeout : 5) * 1000;
    const req = lib.request(url, {method, headers, timeout: timeoutMs}, res => {
      const chunks = [];
      res.on('data', c => chunks.push(c));
      res.on('end', () => {
        const text = Buffer.concat(chunks).toString('utf8');
        let json = null;
        try {
          json = JSON.parse(text);
        } catch (e) {
          json = null;
        }
        if (res.statusCode < 200 || res.statusCode >= 300) {
          const err = json && json.error ? `${json.error.code}: ${json.error.message}` : '';
          reject(Object.assign(new Error(`qpriod at ${base} answered ${res.statusCode} ${err}`.trim()),
                               {status: res.statusCode}));
        } else if (json === null) {
          reject(new Error(`qpriod at ${base} answered something that is not JSON`));
        } else {
          resolve({status: res.statusCode, body: json});
        }
      });
      res.on('error', e => reject(new Error(`cannot reach qpriod at ${base}: ${e.message}`)));
    });
    const unreachable = message => Object.assign(new Error(message), {unreachable: true});
    req.on('timeout', () => req.destroy(new Error(`no answer within ${timeoutMs / 1000} s`)));
    req.on('error', e => reject(unreachable(`cannot reach qpriod at ${base}: ${e.message}`)));
    if (data) req.write(data);
    req.end();
  });
}

function say(line) {
  process.stderr.write(line + '\n');
}

module.exports = {config, parseDuration, parseShare, parseTimeBudget, parseFullEvery, subsetFields, fullRunReason,
                  gitCommitMessage, describeSelection, testId, request, say, defaultChangedSince, gitChangedFiles,
                  fitChangedFiles, gitTopLevel, repositoryPath};
