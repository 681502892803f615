# GitLab CI: run a pytest suite in the order qpriod suggests and record the results, with the qprio
# pytest plugin (the package client/pytest/qprio_pytest/, installed under <prefix>/share/qprio/pytest).
# pytest's exit status and collection are never changed; qpriod down costs one warning line.
# In a merge request pipeline the plugin sends the change since $CI_MERGE_REQUEST_DIFF_BASE_SHA
# (docs/CI.md, "The change under test"); GIT_DEPTH 0 keeps the merge base in the clone.
# CI/CD variables: QPRIO_SERVER (e.g. http://qprio.internal:8080), QPRIO_TOKEN (masked).
# The job image needs the plugin package, e.g. an image built from
#   FROM python:3.12-slim-bookworm
#   COPY client/pytest/qprio_pytest /usr/local/share/qprio/pytest/qprio_pytest
pytest:
  image: registry.example.com/ci/python-qprio:3.12
  variables:
    QPRIO_PROJECT: $CI_PROJECT_PATH_SLUG
    QPRIO_CYCLE: $CI_JOB_ID
    PYTHONPATH: /usr/local/share/qprio/pytest
    GIT_DEPTH: 0
  script:
    - pip install -r requirements.txt pytest
    # Orders, runs and records in one step; --qprio-group module keeps module fixtures warm.
    - pytest -p no:randomly -p qprio_pytest --qprio-group module --junitxml=report.xml
  artifacts:
    when: always
    reports:
      junit: report.xml
