"""The report (``stewart report``, ``report.md``): ``document.py`` runs the paper's scenarios and
writes the document, and each other module writes a section and its figures (``workspace``,
``linearize``, ``calibration``, ``identification``, ``robustness``, ``cueing``). The report
uses the API and the figures; the API imports none of it."""

from stewart.report.document import write_report

__all__ = ["write_report"]
