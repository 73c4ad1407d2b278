"""The file front-end, below every other part of analogsim: the one text reader
and the folder rule for named files (:mod:`.files`), the CSV table reader
(:mod:`.tables`), what the line grammars share (:mod:`.grammar`), the registry
of formats (:mod:`.formats`) and where shipped files live (:mod:`.resources`)."""

from . import formats, tables  # noqa: F401  (the CSV table registers its format)
