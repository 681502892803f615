# GitLab CI: run a pytest suite in the order qpriod suggests, then record the results.
# CI/CD variables: QPRIO_SERVER (e.g. http://qprio.internal:8080), QPRIO_TOKEN (masked).
# The job image needs qprio on PATH, e.g. an image built from
#   FROM python:3.12-slim-bookworm
#   COPY deploy/runtime-packages.txt /tmp/
#   RUN apt-get update && grep -v '^#' /tmp/runtime-packages.txt | xargs apt-get install -y --no-install-recommends
#   COPY --from=qprio:latest /usr/local/bin/qprio /usr/local/bin/qprio
pytest:
  image: registry.example.com/ci/python-qprio:3.12
  variables:
    QPRIO_PROJECT: $CI_PROJECT_PATH_SLUG
  script:
    - pip install -r requirements.txt pytest
    - pytest --collect-only -q | grep '::' > tests.txt
    # Never fails the job: without qpriod it prints the collected order unchanged.
    - qprio prioritize --id-format pytest --cycle "$CI_JOB_ID" --tests-from tests.txt --format pytest > order.txt
    - pytest -p no:randomly --junitxml=report.xml $(cat order.txt)
  after_script:
    # Runs even when the tests failed; warns and exits 0 if qpriod is unreachable.
    - qprio record --id-format pytest --cycle "$CI_JOB_ID" report.xml
  artifacts:
    when: always
    reports:
      junit: report.xml
