<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="(empty)"
	tests="6"
	failures="1"
	disabled="1"
	skipped="2"
	hostname=""
	time="0"
	timestamp="2026-12-13T18:50:22"
	>
	<testcase name="math.add" classname="math.add" time="0.00511734" status="run">
		<system-out></system-out>
	</testcase>
	<testcase name="math.div" classname="math.div" time="0.00468764" status="fail">
		<failure message=""/>
		<system-out>boom
</system-out>
	</testcase>
	<testcase name="io read file" classname="io read file" time="0.0578514" status="run">
		<system-out></system-out>
	</testcase>
	<testcase name="skipper" classname="skipper" time="0.00533565" status="notrun">
		<skipped message="SKIP_RETURN_CODE=77"/>
		<system-out></system-out>
	</testcase>
	<testcase name="disabled_one" classname="disabled_one" time="0" status="disabled">
		<system-out>Disabled</system-out>
	</testcase>
	<testcase name="missing_exe" classname="missing_exe" time="0" status="notrun">
		<skipped message="Unable to find executable"/>
		<system-out>Unable to find executable: /nonexistent/binary</system-out>
	</testcase>
</testsuite>
