"""BML feedback messages in the standard's XML (``feedback.xsd``): what a realizer sends.

:class:`~.realizer.BMLRealizer` decides *when* (the moment things happen, at the frame that
reached them); this module only writes an element: the BML namespace, ``bmla:`` attributes
(``bmla_status`` → ``bmla:status``, ``bmla:posixTime``) as custom attributes, times with 4 decimals.
"""

from __future__ import annotations

import re

from lxml import etree

from .model import BML, BMLA

_TYPE = re.compile(r"^\[([A-Z_]+)\]\s*")  # a diagnostic's [TYPE], the warningFeedback's type


def _element(tag: str, **attributes) -> etree._Element:
    element = etree.Element(f"{{{BML}}}{tag}", nsmap={None: BML, "bmla": BMLA})
    for name, value in attributes.items():
        if value is not None:
            key = f"{{{BMLA}}}{name[5:]}" if name.startswith("bmla_") else name
            element.set(key, f"{value:.4f}" if isinstance(value, float) else str(value))
    return element
