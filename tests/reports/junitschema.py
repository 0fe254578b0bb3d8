"""Validation of JUnit XML against the JUnit.xsd test data."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import xmlschema

XSD = Path(__file__).with_name("JUnit.xsd")


@lru_cache(maxsize=1)
def schema() -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(str(XSD))


def validate(xml_text: str) -> None:
    """Raise if the document does not satisfy the schema."""
    schema().validate(xml_text)
