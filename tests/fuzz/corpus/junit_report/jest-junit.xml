<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="jest tests" tests="5" failures="1" errors="0" time="1.84">
  <testsuite name="cart" errors="0" failures="1" skipped="1" timestamp="2026-12-13T09:12:03" time="1.21" tests="3">
    <testcase classname="cart adds an item" name="cart adds an item" time="0.004">
    </testcase>
    <testcase classname="cart applies a discount code" name="cart applies a discount code" time="0.009">
      <failure>Error: expect(received).toBe(expected) // Object.is equality

Expected: 90
Received: 100
    at Object.toBe (/builds/shop/src/cart.test.js:21:30)</failure>
    </testcase>
    <testcase classname="cart checks out with PayPal" name="cart checks out with PayPal" time="0">
      <skipped/>
    </testcase>
  </testsuite>
  <testsuite name="price formatting" errors="0" failures="0" skipped="0" timestamp="2026-12-13T09:12:04" time="0.63" tests="2">
    <testcase classname="price formatting formats euros" name="price formatting formats euros" time="0.002">
    </testcase>
    <testcase classname="price formatting formats yen without decimals" name="price formatting formats yen without decimals" time="0.001">
    </testcase>
  </testsuite>
</testsuites>
