#!/usr/bin/python3
"""Reads the gtest XML results that catkin wrote and prints failures and one closing line.

Exits non-zero when a test failed, errored, or when no test ran at all.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def _shorten(message, head=300, tail=600):
    """gtest's message starts with the failed expression and ends with what the test streamed
    into it (the reason): a long one keeps both ends."""
    if len(message) <= head + tail:
        return message
    return f"{message[:head]} [...] {message[-tail:]}"


def main() -> int:
    results = Path(sys.argv[1])
    log = sys.argv[2] if len(sys.argv) > 2 else None
    passed = failed = skipped = 0
    failures = []
    files = sorted(results.rglob("*.xml")) if results.is_dir() else []
    for f in files:
        try:
            root = ET.parse(f).getroot()
        except ET.ParseError as e:
            failures.append(f"{f.name}: unreadable result file ({e})")
            failed += 1
            continue
        for case in root.iter("testcase"):
            name = f"{case.get('classname')}.{case.get('name')}"
            bad = case.find("failure") if case.find("failure") is not None else case.find("error")
            if bad is not None:
                failed += 1
                message = (bad.get("message") or bad.text or "").strip()
                failures.append(f"{name}: {_shorten(message)}")
            elif case.find("skipped") is not None or case.get("status") == "notrun":
                skipped += 1
            else:
                passed += 1
    for line in failures:
        print("FAILED", line)
    if failures and log:
        print(f"(full output in {log})")
    print(f"{len(files)} result files")
    print(f"tests: {passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
