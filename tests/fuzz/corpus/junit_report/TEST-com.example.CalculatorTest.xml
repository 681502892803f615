<?xml version="1.0" encoding="UTF-8"?>
<testsuite xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="https://maven.apache.org/surefire/maven-surefire-plugin/xsd/surefire-test-report-3.0.xsd" version="3.0" name="com.example.CalculatorTest" time="2.031" tests="5" errors="1" skipped="1" failures="1" flakes="1">
  <properties>
    <property name="java.version" value="17.0.9"/>
    <property name="surefire.rerunFailingTestsCount" value="2"/>
  </properties>
  <testcase name="addsTwoNumbers" classname="com.example.CalculatorTest" time="0.012"/>
  <testcase name="dividesByZero" classname="com.example.CalculatorTest" time="0.004">
    <failure message="expected: &lt;Infinity&gt; but was: &lt;NaN&gt;" type="org.opentest4j.AssertionFailedError"><![CDATA[org.opentest4j.AssertionFailedError: expected: <Infinity> but was: <NaN>
	at com.example.CalculatorTest.dividesByZero(CalculatorTest.java:31)]]></failure>
    <rerunFailure message="expected: &lt;Infinity&gt; but was: &lt;NaN&gt;" type="org.opentest4j.AssertionFailedError">
      <stackTrace><![CDATA[org.opentest4j.AssertionFailedError: expected: <Infinity> but was: <NaN>
	at com.example.CalculatorTest.dividesByZero(CalculatorTest.java:31)]]></stackTrace>
    </rerunFailure>
    <rerunFailure message="expected: &lt;Infinity&gt; but was: &lt;NaN&gt;" type="org.opentest4j.AssertionFailedError">
      <stackTrace><![CDATA[org.opentest4j.AssertionFailedError: expected: <Infinity> but was: <NaN>]]></stackTrace>
    </rerunFailure>
  </testcase>
  <testcase name="loadsRemoteRates" classname="com.example.CalculatorTest" time="1.502">
    <flakyFailure message="Connection reset" type="java.net.SocketException">
      <stackTrace><![CDATA[java.net.SocketException: Connection reset
	at com.example.RatesClient.fetch(RatesClient.java:88)]]></stackTrace>
      <system-out><![CDATA[fetching rates from sandbox]]></system-out>
    </flakyFailure>
  </testcase>
  <testcase name="parsesLocale(String)[2]" classname="com.example.CalculatorTest" time="0.501">
    <error message="Locale not installed" type="java.lang.IllegalStateException"><![CDATA[java.lang.IllegalStateException: Locale not installed
	at com.example.Calculator.parse(Calculator.java:54)]]></error>
    <rerunError message="Locale not installed" type="java.lang.IllegalStateException">
      <stackTrace><![CDATA[java.lang.IllegalStateException: Locale not installed]]></stackTrace>
    </rerunError>
  </testcase>
  <testcase name="roundsHalfEven" classname="com.example.CalculatorTest" time="0">
    <skipped message="@Disabled until JDK-8294321 is fixed"/>
  </testcase>
</testsuite>
