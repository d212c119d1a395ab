"""Parameter sections of the axial piston pump and its circuit (model-spec §3).

Add section dataclasses here and list them in ``SECTIONS`` (TOML table name -> class); add the matching
tables, every value tagged with its source, to ``paper.toml``.
"""

from __future__ import annotations

#: TOML table name -> section, in file order.
SECTIONS: dict[str, type] = {}
