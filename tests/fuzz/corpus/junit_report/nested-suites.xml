<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="all" tests="4">
  <testcase classname="root" name="first" time="1.0"/>
  <testsuite name="inner">
    <testsuite name="innermost">
      <testcase classname="deep.Suite" name="second" time="2.0">
        <error message="timeout"/>
      </testcase>
    </testsuite>
    <testcase classname="deep" name="third" time="3,000.5"/>
  </testsuite>
  <testcase classname="root" name="fourth" time="not-a-number"/>
</testsuite>
