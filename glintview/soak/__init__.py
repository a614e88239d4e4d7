"""Reliability at scale (issue 14): the parameter fuzz, the kill test's writer, the soak report.

``python -m glintview.soak`` (``make soak``) runs the long versions and writes
docs/reliability.md; the tests run the short ones.
"""
