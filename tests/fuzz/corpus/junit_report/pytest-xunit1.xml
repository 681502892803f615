<?xml version="1.0" encoding="utf-8"?><testsuites><testsuite name="pytest" errors="1" failures="2" skipped="2" tests="9" time="0.126" timestamp="2026-12-13T19:00:33.665771" hostname="vm"><testcase classname="tests.unit.test_parser" name="test_parses_empty" file="tests/unit/test_parser.py" line="2" time="0.001" /><testcase classname="tests.unit.test_parser" name="test_doubles[1.5-3.0]" file="tests/unit/test_parser.py" line="5" time="0.001" /><testcase classname="tests.unit.test_parser" name="test_doubles[2-5]" file="tests/unit/test_parser.py" line="5" time="0.009"><failure message="assert (2 * 2) == 5">value = 2, expected = 5

    @pytest.mark.parametrize("value,expected", [(1.5, 3.0), (2, 5)])
    def test_doubles(value, expected):
&gt;       assert value * 2 == expected
E       assert (2 * 2) == 5

tests/unit/test_parser.py:8: AssertionError</failure></testcase><testcase classname="tests.unit.test_parser" name="test_database" file="tests/unit/test_parser.py" line="9" time="0.000"><skipped type="pytest.skip" message="needs a database">/builds/acme/parser/tests/unit/test_parser.py:10: needs a database</skipped></testcase><testcase classname="tests.unit.test_parser" name="test_known_bug" file="tests/unit/test_parser.py" line="13" time="0.000"><skipped type="pytest.xfail" message="known bug" /></testcase><testcase classname="tests.unit.test_parser.TestTokenizer" name="test_splits_words" file="tests/unit/test_parser.py" line="18" time="0.000" /><testcase classname="tests.unit.test_parser.TestTokenizer" name="test_raises_on_none" file="tests/unit/test_parser.py" line="21" time="0.001"><failure message="TypeError: boom">self = &lt;tests.unit.test_parser.TestTokenizer object at 0x7f19c675ded0&gt;

    def test_raises_on_none(self):
&gt;       raise TypeError("boom")
E       TypeError: boom

tests/unit/test_parser.py:23: TypeError</failure></testcase><testcase classname="tests.unit.test_parser.TestTokenizer.TestNested" name="test_inner" file="tests/unit/test_parser.py" line="25" time="0.000" /><testcase classname="tests.unit.test_parser" name="test_uses_broken" file="tests/unit/test_parser.py" line="32" time="0.000"><error message="failed on setup with &quot;RuntimeError: fixture setup failed&quot;">@pytest.fixture
    def broken():
&gt;       raise RuntimeError("fixture setup failed")
E       RuntimeError: fixture setup failed

tests/unit/test_parser.py:31: RuntimeError</error></testcase></testsuite></testsuites>