"""The run's summary shows why each module over 400 lines is one room (test_architecture records
the reason each such module's docstring gives)."""


def pytest_terminal_summary(terminalreporter):
    reasons = [value for report in terminalreporter.stats.get("passed", [])
               for key, value in getattr(report, "user_properties", []) if key == "long_module"]
    if reasons:
        terminalreporter.write_sep("-", "modules over 400 lines, and why each is one room")
        for reason in reasons:
            terminalreporter.write_line(reason)
