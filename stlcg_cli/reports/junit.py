"""JUnit XML from cases, in the shape the common JUnit.xsd (Jenkins, GitLab) accepts.

The document is ``<testsuites>`` holding one ``<testsuite>`` per suite (with ``package`` and
``id``, its ``properties``, then its test cases, then ``system-out`` and ``system-err``); a
case that failed carries ``<failure message= type=>details</failure>``, one that could not be
checked ``<error ...>``. That schema has no attributes for a case's file and line, so the
location leads the message and the details instead.
"""

from __future__ import annotations

import re
import socket
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .cases import ERROR, FAILED, Case, Suite

#: Characters XML 1.0 cannot hold, even escaped.
_INVALID_XML = re.compile("[^\u0009\u000a\u000d\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def clean_text(text: str) -> str:
    """Text with the characters XML 1.0 forbids replaced by U+FFFD."""
    return _INVALID_XML.sub("\ufffd", text)


def _token(text: str) -> str:
    """An xs:token value: no leading, trailing or repeated whitespace, never empty."""
    return " ".join(clean_text(text).split()) or "unnamed"


def _decimal(seconds: float) -> str:
    return f"{max(float(seconds), 0.0):.6f}"


def junit_xml(
    suites: Sequence[Suite], *, timestamp: datetime | None = None, hostname: str | None = None
) -> str:
    """The JUnit XML document (text) for the suites."""
    when = (timestamp or datetime.now(timezone.utc)).strftime("%Y-%m-%dT%H:%M:%S")
    host = _token(hostname or socket.gethostname() or "localhost")
    root = ET.Element("testsuites")  # the schema gives the aggregate no attributes
    for index, suite in enumerate(suites):
        element = ET.SubElement(root, "testsuite", {
            "name": _token(suite.name),
            "package": "stlplan",
            "id": str(index),
            "timestamp": when,
            "hostname": host,
            "tests": str(len(suite.cases)),
            "failures": str(suite.failures),
            "errors": str(suite.errors),
            "time": _decimal(suite.seconds),
        })
        properties = ET.SubElement(element, "properties")
        for key, value in suite.properties.items():
            ET.SubElement(properties, "property", {"name": _token(key),
                                                   "value": clean_text(str(value))})
        for case in suite.cases:
            _case(element, case)
        ET.SubElement(element, "system-out").text = ""
        ET.SubElement(element, "system-err").text = ""
    ET.indent(root)
    body = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


def _case(parent: ET.Element, case: Case) -> None:
    element = ET.SubElement(parent, "testcase", {
        "name": _token(case.name),
        "classname": _token(case.classname),
        "time": _decimal(case.seconds),
    })
    if case.outcome not in (FAILED, ERROR):
        return
    where = case.location
    message = f"{where}: {case.message}" if where else case.message
    details = case.details or case.message
    if where and not details.startswith(where):
        details = f"{where}: {details}"
    tag = "failure" if case.outcome == FAILED else "error"
    child = ET.SubElement(element, tag, {
        "message": clean_text(" ".join(message.split("\n"))),
        "type": _token(case.kind or ("violated" if case.outcome == FAILED else "error")),
    })
    child.text = clean_text(details)


def write_junit(path: str | Path, suites: Sequence[Suite], **kwargs: Any) -> None:
    """Write the JUnit XML document atomically (the old file or the new, never half)."""
    from ..io import write_atomic

    write_atomic(path, junit_xml(suites, **kwargs))
