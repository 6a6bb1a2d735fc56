"""Reports: a self-contained HTML page of sections with tables and figures."""

from .html import VERDICTS, Report, Section, numeric_verdict

__all__ = ["VERDICTS", "Report", "Section", "numeric_verdict"]
