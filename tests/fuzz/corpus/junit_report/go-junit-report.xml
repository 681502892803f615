<?xml version="1.0" encoding="UTF-8"?>
<testsuites tests="5" failures="1" errors="1" skipped="1">
	<testsuite name="example.com/shop/cart" tests="3" failures="1" errors="0" id="0" hostname="runner-7" skipped="1" time="0.412" timestamp="2026-12-13T09:20:11Z">
		<properties>
			<property name="go.version" value="go1.21.5 linux/amd64"></property>
		</properties>
		<testcase name="TestAddItem" classname="example.com/shop/cart" time="0.001"></testcase>
		<testcase name="TestDiscount/ten_percent" classname="example.com/shop/cart" time="0.300">
			<failure message="Failed"><![CDATA[    cart_test.go:42: got 100, want 90]]></failure>
		</testcase>
		<testcase name="TestCheckoutPayPal" classname="example.com/shop/cart" time="0.000">
			<skipped message="Skipped"><![CDATA[    cart_test.go:57: sandbox credentials missing]]></skipped>
		</testcase>
	</testsuite>
	<testsuite name="example.com/shop/price" tests="2" failures="0" errors="1" id="1" hostname="runner-7" skipped="0" time="0.020" timestamp="2026-12-13T09:20:11Z">
		<testcase name="TestFormat" classname="example.com/shop/price" time="0.020"></testcase>
		<testcase name="[setup failed]" classname="example.com/shop/price" time="0.000">
			<error message="Runtime error"><![CDATA[panic: runtime error: index out of range [3] with length 3]]></error>
		</testcase>
	</testsuite>
</testsuites>
