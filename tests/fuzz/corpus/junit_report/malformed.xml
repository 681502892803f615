<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="truncated" tests="2">
  <testcase classname="app.Core" name="starts" time="0.1"/>
  <testcase classname="app.Core" name="stops" time="0.2">
    <failure message="killed by the OOM killer"
</testsuite>
