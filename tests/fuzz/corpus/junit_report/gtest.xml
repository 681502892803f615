<?xml version="1.0" encoding="UTF-8"?>
<testsuites tests="9" failures="2" disabled="1" errors="0" time="0.02" timestamp="2026-12-13T18:50:38.733" name="AllTests">
  <testsuite name="MathTest" tests="3" failures="1" disabled="1" skipped="0" errors="0" time="0" timestamp="2026-12-13T18:50:38.733">
    <testcase name="Adds" file="t.cpp" line="3" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.733" classname="MathTest" />
    <testcase name="Divides" file="t.cpp" line="4" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.733" classname="MathTest">
      <failure message="t.cpp:4&#x0A;Expected equality of these values:&#x0A;  4&#x0A;  7 / 2&#x0A;    Which is: 3&#x0A;integer division" type=""><![CDATA[t.cpp:4
Expected equality of these values:
  4
  7 / 2
    Which is: 3
integer division]]></failure>
    </testcase>
    <testcase name="DISABLED_Slow" file="t.cpp" line="5" status="notrun" result="suppressed" time="0" timestamp="1970-01-01T00:00:00.000" classname="MathTest" />
  </testsuite>
  <testsuite name="IoTest" tests="1" failures="0" disabled="0" skipped="1" errors="0" time="0" timestamp="2026-12-13T18:50:38.733">
    <testcase name="SkipsWithoutNetwork" file="t.cpp" line="6" status="run" result="skipped" time="0" timestamp="2026-12-13T18:50:38.733" classname="IoTest">
      <skipped message="t.cpp:6&#x0A;no network"><![CDATA[t.cpp:6
no network]]></skipped>
    </testcase>
  </testsuite>
  <testsuite name="Widget" tests="1" failures="0" disabled="0" skipped="0" errors="0" time="0.02" timestamp="2026-12-13T18:50:38.733">
    <testcase name="Widget" file="t.cpp" line="7" status="run" result="completed" time="0.02" timestamp="2026-12-13T18:50:38.733" classname="Widget" />
  </testsuite>
  <testsuite name="TypedTest/0" tests="1" failures="0" disabled="0" skipped="0" errors="0" time="0" timestamp="2026-12-13T18:50:38.753">
    <testcase name="DefaultIsZero" type_param="int" file="t.cpp" line="14" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.753" classname="TypedTest/0" />
  </testsuite>
  <testsuite name="TypedTest/1" tests="1" failures="0" disabled="0" skipped="0" errors="0" time="0" timestamp="2026-12-13T18:50:38.753">
    <testcase name="DefaultIsZero" type_param="double" file="t.cpp" line="14" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.753" classname="TypedTest/1" />
  </testsuite>
  <testsuite name="Small/RangeTest" tests="2" failures="1" disabled="0" skipped="0" errors="0" time="0" timestamp="2026-12-13T18:50:38.753">
    <testcase name="InBounds/0" value_param="1" file="t.cpp" line="9" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.753" classname="Small/RangeTest" />
    <testcase name="InBounds/1" value_param="5" file="t.cpp" line="9" status="run" result="completed" time="0" timestamp="2026-12-13T18:50:38.753" classname="Small/RangeTest">
      <failure message="t.cpp:9&#x0A;Expected: (GetParam()) &lt; (3), actual: 5 vs 3" type=""><![CDATA[t.cpp:9
Expected: (GetParam()) < (3), actual: 5 vs 3]]></failure>
    </testcase>
  </testsuite>
</testsuites>
