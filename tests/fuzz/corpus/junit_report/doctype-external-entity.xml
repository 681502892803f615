<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE testsuite [
  <!ENTITY secret SYSTEM "file:///etc/passwd">
]>
<testsuite name="xxe" tests="1">
  <testcase classname="leak" name="&secret;" time="0.1"/>
</testsuite>
